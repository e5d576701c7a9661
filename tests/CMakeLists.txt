find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per part of src/, each built from every .cpp in its folder.
function(granmix_test part)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  # skip_guard.cpp: a skip is a failure unless it is GRANMIX_OPTIONAL_SKIP("reason")
  add_executable(test_${part} ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/skip_guard.cpp)
  target_include_directories(test_${part} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${part} PRIVATE granmix_engine GTest::gtest_main ${ARGN})
  # tests read only the source tree (tests/data/) and the build tree, never ../shared
  target_compile_definitions(test_${part} PRIVATE GRANMIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             GRANMIX_EXE="$<TARGET_FILE:granmix>")
  add_dependencies(test_${part} granmix)  # the CLI tests run it: never absent, so never skipped
  # one thread per test: ctest runs two at once on two cores, and threads that wait on a
  # descheduled partner spin (tests/core/test_threads.cpp sets its own counts)
  gtest_discover_tests(test_${part} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_NUM_THREADS=1)
endfunction()

# No test source may skip without a stated reason (see tests/support/optional_skip.hpp).
add_test(NAME tests_skip_only_optional
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_skips.cmake)

# The figures quoted in README.md and docs/*.md against the committed data (docs/data/).
find_program(GRANMIX_DOC_PYTHON3 NAMES python3)
if(GRANMIX_DOC_PYTHON3)
  add_test(NAME doc_figures COMMAND ${GRANMIX_DOC_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_doc_figures.py ${PROJECT_SOURCE_DIR})
endif()

# docs/format.md names every column of a real run's states.csv and pv.csv, and README.md and
# docs/*.md name no path outside the repository.
find_program(GRANMIX_FORMAT_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(GRANMIX_FORMAT_PYTHON3)
  add_test(NAME format_doc COMMAND ${GRANMIX_FORMAT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_format_doc.py
                                   ${PROJECT_SOURCE_DIR} $<TARGET_FILE:granmix>)
  set_tests_properties(format_doc PROPERTIES TIMEOUT 300)
endif()

# Each module library calls only into the modules below it (docs/design.md): checked on the
# archives' symbols, since a static link resolves a wrong-way call silently when both are linked.
if(GRANMIX_DOC_PYTHON3)
  set(_layers
      contact=$<TARGET_FILE:granmix_contact>
      core=$<TARGET_FILE:granmix_core>:contact
      integrate=$<TARGET_FILE:granmix_integrate>:core,contact
      io=$<TARGET_FILE:granmix_io>:core,contact
      analysis=$<TARGET_FILE:granmix_analysis>:core,contact
      protocol=$<TARGET_FILE:granmix_protocol>:integrate,io,analysis,core,contact)
  if(TARGET granmix_pores)
    list(APPEND _layers pores=$<TARGET_FILE:granmix_pores>:analysis,core,contact)
  endif()
  if(TARGET granmix_sundials)
    list(APPEND _layers equilibrium=$<TARGET_FILE:granmix_sundials>:integrate,analysis,core,contact)
  endif()
  add_test(NAME module_layering COMMAND ${GRANMIX_DOC_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${_layers})
endif()

granmix_test(core)
granmix_test(contact)
granmix_test(integrate)
granmix_test(io HDF5::HDF5 ZLIB::ZLIB)
granmix_test(analysis)
granmix_test(protocol)
granmix_test(apps)
if(TARGET granmix_pores)
  granmix_test(pores granmix_pores)
  # scripts/pore_study.py: its helpers, and the study end to end on notebooks/data
  find_program(GRANMIX_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(GRANMIX_PYTHON3)
    add_test(NAME pore_study COMMAND ${GRANMIX_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_pore_study.py)
    set_tests_properties(pore_study PROPERTIES TIMEOUT 300
                         ENVIRONMENT "GRANMIX_EXE=$<TARGET_FILE:granmix>")
  endif()
endif()
if(TARGET granmix_sundials)
  granmix_test(equilibrium granmix_sundials)
endif()

# Snapshots and trajectories read by MDAnalysis' H5MD reader, and their XDMF by ParaView
# (pvbatch; skipped, exit 77, where ParaView's Python modules are not installed).
find_program(GRANMIX_SYS_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(GRANMIX_SYS_PYTHON3)
  add_test(NAME h5md_mdanalysis COMMAND ${GRANMIX_SYS_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_h5md_mdanalysis.py
                                        $<TARGET_FILE:granmix>)
  set_tests_properties(h5md_mdanalysis PROPERTIES TIMEOUT 300)
  add_test(NAME xdmf_paraview COMMAND ${GRANMIX_SYS_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_xdmf_paraview.py
                                      $<TARGET_FILE:granmix>)
  set_tests_properties(xdmf_paraview PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# The notebooks (notebooks/0*.ipynb) executed headless on the shipped sweep (notebooks/data);
# left out where Jupyter is not installed (scripts/setup installs it).
find_program(GRANMIX_JUPYTER_NBCONVERT jupyter-nbconvert)
if(GRANMIX_JUPYTER_NBCONVERT)
  add_test(NAME notebooks
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/notebooks/run_notebooks.sh ${PROJECT_SOURCE_DIR}
                   ${GRANMIX_JUPYTER_NBCONVERT} $<TARGET_FILE:granmix>)
  set_tests_properties(notebooks PROPERTIES TIMEOUT 300)
  if(TARGET granmix_python)  # the notebooks use the module (notebooks/granmix_nb.py)
    set_tests_properties(notebooks PROPERTIES ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  endif()
endif()

# The Python module (tests/python, pytest): left out when it is not built (GRANMIX_PYTHON) or
# pytest is missing (Debian: python3-pytest).
if(TARGET granmix_python)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest" RESULT_VARIABLE _granmix_no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  if(_granmix_no_pytest EQUAL 0)
    add_test(NAME python COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python PROPERTIES TIMEOUT 600 ENVIRONMENT
                         "PYTHONPATH=${PROJECT_BINARY_DIR}/python;GRANMIX_EXE=$<TARGET_FILE:granmix>;PYTHONDONTWRITEBYTECODE=1")
  else()
    message(STATUS "pytest not found for ${Python_EXECUTABLE}: ctest `python` left out")
  endif()
endif()

# cmake --install into a temporary prefix, then an outside project with find_package(granmix)
# built against it and run (tests/cmake_consumer). Not in the sanitizer builds: their libraries
# need the sanitizer runtime at the consumer's link, which the package does not carry.
if(NOT GRANMIX_SANITIZE AND NOT GRANMIX_FUZZ)
  add_test(NAME cmake_install_consumer
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cmake_consumer/check_install.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(cmake_install_consumer PROPERTIES TIMEOUT 900)
endif()

# A sweep through a real Slurm job array on a one-node cluster that the script starts and stops
# (munged, slurmctld, slurmd on localhost; docs/cluster.md); left out where Slurm or munge is not
# installed (scripts/setup installs them). Exit 77 (needs root) counts as skipped, with the
# reason in the output. RUN_SERIAL: it uses both cores and two ports of its own.
find_program(GRANMIX_SLURMCTLD slurmctld PATHS /usr/sbin /sbin)
find_program(GRANMIX_SLURMD slurmd PATHS /usr/sbin /sbin)
find_program(GRANMIX_MUNGED munged PATHS /usr/sbin /sbin)
find_program(GRANMIX_SBATCH sbatch)
if(GRANMIX_SLURMCTLD AND GRANMIX_SLURMD AND GRANMIX_MUNGED AND GRANMIX_SBATCH)
  add_test(NAME slurm_array COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_array_test.sh $<TARGET_FILE:granmix>)
  set_tests_properties(slurm_array PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
endif()

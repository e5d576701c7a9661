cmake_minimum_required(VERSION 3.25)
project(granmix VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(GRANMIX_NATIVE "Optimise for this machine's CPU (-march=native); OFF: a portable build (GRANMIX_ARCH)" ON)
# With GRANMIX_NATIVE=OFF: the -march of the build. Empty is the compiler's default target
# (x86-64 on Debian: runs on every x86-64 node of a cluster with mixed CPUs); x86-64-v3 needs
# AVX2. docs/performance.md ("Portable build and -fPIC") gives the cost.
set(GRANMIX_ARCH "" CACHE STRING "-march value when GRANMIX_NATIVE=OFF (empty: the compiler's default)")
option(GRANMIX_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
# inside another project (add_subdirectory), only the libraries and the CLI are built by default
option(GRANMIX_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(GRANMIX_BUILD_BENCH "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(GRANMIX_WITH_PORES "Build the CGAL pore analyser" ON)
option(GRANMIX_WITH_SUNDIALS "Build the SUNDIALS equilibrium check and integrators" ON)
option(GRANMIX_FUZZ "Build the libFuzzer targets in fuzz/ (clang; docs/fuzzing.md)" OFF)
# The Python module (python/, docs/python.md): on by default when pybind11 is found. Debian's
# pybind11-dev goes with Debian's /usr/bin/python3; an interpreter first on PATH (pyenv, conda)
# would build a module that interpreter cannot load, so /usr/bin/python3 is preferred.
if(NOT DEFINED GRANMIX_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the granmix module")
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  set(_granmix_python_default OFF)
  # not with the sanitizers: an instrumented extension does not load into a plain interpreter
  if(pybind11_FOUND AND PROJECT_IS_TOP_LEVEL AND NOT GRANMIX_SANITIZE AND NOT GRANMIX_FUZZ)
    set(_granmix_python_default ON)
  endif()
endif()
option(GRANMIX_PYTHON "Build the Python module granmix (pybind11)" ${_granmix_python_default})
# The module libraries are linked into the Python extension (a shared object), so they are
# position independent; installed, they serve other shared libraries too. The engine's cost
# of -fPIC is measured in docs/performance.md ("Portable build and -fPIC").
if(NOT DEFINED CMAKE_POSITION_INDEPENDENT_CODE)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
if(GRANMIX_PYTHON AND NOT CMAKE_POSITION_INDEPENDENT_CODE)
  message(FATAL_ERROR "GRANMIX_PYTHON needs CMAKE_POSITION_INDEPENDENT_CODE=ON (the extension links the module libraries)")
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(GRANMIX_NATIVE AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-march=native)
elseif(NOT GRANMIX_NATIVE AND GRANMIX_ARCH)
  add_compile_options(-march=${GRANMIX_ARCH})
endif()
if(GRANMIX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRANMIX_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRANMIX_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  # Every library source gets the fuzzer's coverage hooks and the sanitizers; the fuzz
  # targets add -fsanitize=fuzzer (fuzz/CMakeLists.txt). UB aborts so libFuzzer sees it.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
include(GNUInstallDirs)

# Version string recorded in every run's output.
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE GRANMIX_GIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GRANMIX_GIT)
  set(GRANMIX_GIT "unknown")
endif()

# ---- one library per module of src/, linked in the direction docs/design.md draws ----
#   contact -> core -> {integrate, io, analysis} -> protocol -> {pores, equilibrium} -> apps
# (A -> B: B uses A). Static libraries are linked in that order, so a module that calls into a
# module above it leaves an undefined symbol and the link fails.
# threads inside a run: OpenMP (GCC's libgomp), docs/performance.md "Threads"
find_package(OpenMP REQUIRED COMPONENTS CXX)
function(granmix_module name)
  file(GLOB srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(granmix_${name} STATIC ${srcs} ${ARGN})
  target_include_directories(granmix_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(granmix_${name} PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads OpenMP::OpenMP_CXX)
  target_compile_features(granmix_${name} PUBLIC cxx_std_20)
  # Eigen would parallelise its own products under OpenMP; granmix's threads are its own
  # (results independent of the thread count), so Eigen stays serial
  target_compile_definitions(granmix_${name} PUBLIC EIGEN_DONT_PARALLELIZE)
endfunction()
configure_file(src/core/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp @ONLY)
granmix_module(contact)
granmix_module(core ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp)
target_link_libraries(granmix_core PUBLIC granmix_contact)
granmix_module(integrate)
target_link_libraries(granmix_integrate PUBLIC granmix_core)
granmix_module(io)
target_link_libraries(granmix_io PUBLIC granmix_core PRIVATE HDF5::HDF5 ZLIB::ZLIB)
granmix_module(analysis)
target_link_libraries(granmix_analysis PUBLIC granmix_core)
granmix_module(protocol)
target_link_libraries(granmix_protocol PUBLIC granmix_integrate granmix_io granmix_analysis
                      PRIVATE tomlplusplus::tomlplusplus)
# everything that needs neither CGAL nor SUNDIALS
add_library(granmix_engine INTERFACE)
target_link_libraries(granmix_engine INTERFACE granmix_protocol)

# ---- pore analyser (CGAL stays in here) ----
if(GRANMIX_WITH_PORES)
  find_package(CGAL REQUIRED)
  file(GLOB GRANMIX_PORES_SOURCES CONFIGURE_DEPENDS src/pores/*.cpp)
  add_library(granmix_pores STATIC ${GRANMIX_PORES_SOURCES})
  target_include_directories(granmix_pores PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(granmix_pores PUBLIC granmix_analysis PRIVATE CGAL::CGAL)
  target_compile_definitions(granmix_pores PUBLIC GRANMIX_HAVE_PORES=1)
endif()

# ---- SUNDIALS solvers (KINSOL certificate, CVODE/ARKODE steppers) ----
if(GRANMIX_WITH_SUNDIALS)
  find_package(SUNDIALS REQUIRED)
  file(GLOB GRANMIX_SUNDIALS_SOURCES CONFIGURE_DEPENDS src/equilibrium/*.cpp)
  if(GRANMIX_SUNDIALS_SOURCES)
    add_library(granmix_sundials STATIC ${GRANMIX_SUNDIALS_SOURCES})
    target_include_directories(granmix_sundials PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(granmix_sundials PUBLIC granmix_integrate granmix_analysis
                          PRIVATE SUNDIALS::kinsol SUNDIALS::cvode SUNDIALS::nvecserial
                                  SUNDIALS::sunlinsolklu SUNDIALS::sunmatrixsparse SUNDIALS::sunlinsolspgmr)
    target_compile_definitions(granmix_sundials PUBLIC GRANMIX_HAVE_SUNDIALS=1)
  endif()
endif()

if(GRANMIX_FUZZ)
  add_subdirectory(fuzz)
endif()

# ---- command line ----
file(GLOB GRANMIX_APP_SOURCES CONFIGURE_DEPENDS apps/*.cpp)
# commands that need an optional part are left out when that part is not built
if(NOT TARGET granmix_pores)
  list(FILTER GRANMIX_APP_SOURCES EXCLUDE REGEX "cmd_pores[^/]*\\.cpp$")
endif()
if(NOT TARGET granmix_sundials)
  list(FILTER GRANMIX_APP_SOURCES EXCLUDE REGEX "cmd_(certify|equilibrium)[^/]*\\.cpp$")
endif()
add_executable(granmix ${GRANMIX_APP_SOURCES})
target_include_directories(granmix PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(granmix PRIVATE granmix_engine CLI11::CLI11 tomlplusplus::tomlplusplus)
if(TARGET granmix_pores)
  target_link_libraries(granmix PRIVATE granmix_pores)
endif()
if(TARGET granmix_sundials)
  target_link_libraries(granmix PRIVATE granmix_sundials)
endif()

# for another project: add_subdirectory(granmix) and target_link_libraries(x PRIVATE granmix::granmix)
add_library(granmix_all INTERFACE)
target_link_libraries(granmix_all INTERFACE granmix_engine)
if(TARGET granmix_pores)
  target_link_libraries(granmix_all INTERFACE granmix_pores)
endif()
if(TARGET granmix_sundials)
  target_link_libraries(granmix_all INTERFACE granmix_sundials)
endif()
add_library(granmix::granmix ALIAS granmix_all)

if(GRANMIX_PYTHON)
  add_subdirectory(python)
endif()

include(${PROJECT_SOURCE_DIR}/cmake/install.cmake)  # cmake --install: CLI, headers, libraries, granmixConfig.cmake

if(GRANMIX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRANMIX_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The Python module `granmix` (docs/python.md): the extension granmix._granmix (pybind11,
# module.cpp) over the same libraries as the CLI, and the package granmix/ around it (tables as
# numpy arrays or pandas DataFrames). Built into ${PROJECT_BINARY_DIR}/python/granmix, so that
# PYTHONPATH=build/release/python imports it; installed into GRANMIX_PYTHON_INSTALL_DIR.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)

set(GRANMIX_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/granmix)
pybind11_add_module(granmix_python module.cpp)
set_target_properties(granmix_python PROPERTIES OUTPUT_NAME _granmix
                      LIBRARY_OUTPUT_DIRECTORY ${GRANMIX_PYTHON_PACKAGE_DIR})
target_include_directories(granmix_python PRIVATE ${PROJECT_SOURCE_DIR}/apps)  # degenerate.hpp, as the CLI
target_link_libraries(granmix_python PRIVATE granmix_engine)
if(TARGET granmix_pores)
  target_link_libraries(granmix_python PRIVATE granmix_pores)
endif()
if(TARGET granmix_sundials)
  target_link_libraries(granmix_python PRIVATE granmix_sundials)
endif()

# the pure-Python part, copied next to the extension (configure_file copies again when it changes)
file(GLOB GRANMIX_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/granmix/*.py)
foreach(f ${GRANMIX_PYTHON_SOURCES})
  get_filename_component(n ${f} NAME)
  configure_file(${f} ${GRANMIX_PYTHON_PACKAGE_DIR}/${n} COPYONLY)
endforeach()

set(GRANMIX_PYTHON_INSTALL_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages
    CACHE STRING "where the package granmix/ is installed (relative to the prefix)")
install(TARGETS granmix_python LIBRARY DESTINATION ${GRANMIX_PYTHON_INSTALL_DIR}/granmix)
install(FILES ${GRANMIX_PYTHON_SOURCES} DESTINATION ${GRANMIX_PYTHON_INSTALL_DIR}/granmix)

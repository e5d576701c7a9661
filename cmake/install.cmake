# cmake --install [--prefix P]: the granmix CLI, the headers, the module libraries and a CMake
# package, so that another project can do
#   find_package(granmix 0.1 REQUIRED)   # CMAKE_PREFIX_PATH=P
#   target_link_libraries(x PRIVATE granmix::granmix)
# granmix::granmix is everything built (granmix_all); granmix::granmix_engine the part without
# CGAL and SUNDIALS; each module library is granmix::granmix_<module>. The Python module is
# installed by python/CMakeLists.txt. Included from the top-level CMakeLists.txt.
include(CMakePackageConfigHelpers)
set(GRANMIX_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/granmix
    CACHE STRING "where granmixConfig.cmake is installed (relative to the prefix)")

set(_granmix_export granmix_contact granmix_core granmix_integrate granmix_io granmix_analysis
    granmix_protocol granmix_engine granmix_all)
set(GRANMIX_HAVE_PORES_INSTALLED OFF)
set(GRANMIX_HAVE_SUNDIALS_INSTALLED OFF)
if(TARGET granmix_pores)
  list(APPEND _granmix_export granmix_pores)
  set(GRANMIX_HAVE_PORES_INSTALLED ON)
endif()
if(TARGET granmix_sundials)
  list(APPEND _granmix_export granmix_sundials)
  set(GRANMIX_HAVE_SUNDIALS_INSTALLED ON)
endif()
# granmix_all is exported as granmix::granmix, the name add_subdirectory users have (the alias)
set_target_properties(granmix_all PROPERTIES EXPORT_NAME granmix)

install(TARGETS granmix RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${_granmix_export} EXPORT granmixTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/granmix DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT granmixTargets NAMESPACE granmix:: DESTINATION ${GRANMIX_INSTALL_CMAKEDIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/granmixConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/granmixConfig.cmake
                              INSTALL_DESTINATION ${GRANMIX_INSTALL_CMAKEDIR}
                              PATH_VARS CMAKE_INSTALL_BINDIR)
# 0.x: a minor version may change the interface
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/granmixConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/granmixConfig.cmake ${PROJECT_BINARY_DIR}/cmake/granmixConfigVersion.cmake
        DESTINATION ${GRANMIX_INSTALL_CMAKEDIR})

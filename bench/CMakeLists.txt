find_package(benchmark REQUIRED)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  if(name STREQUAL "bench_pores" AND NOT TARGET granmix_pores)
    continue()  # pore analyser disabled (GRANMIX_WITH_PORES=OFF)
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE granmix_engine benchmark::benchmark)
  # shared helpers (packed states, tiling) live in tests/support/; packed states are cached in
  # the build tree so that reruns do not regenerate them
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE GRANMIX_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
                             GRANMIX_BENCH_CACHE_DIR="${PROJECT_BINARY_DIR}/bench_cache")
  if(name STREQUAL "bench_pores")
    target_link_libraries(${name} PRIVATE granmix_pores)
  endif()
endforeach()

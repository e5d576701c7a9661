# libFuzzer targets (docs/fuzzing.md): one executable per fuzz/fuzz_*.cpp, linked against the
# library built with -fsanitize=fuzzer-no-link,address,undefined (top-level CMakeLists.txt,
# GRANMIX_FUZZ=ON). Configure with the `fuzz` preset (clang); run with scripts/fuzz.
file(GLOB GRANMIX_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(GRANMIX_FUZZ_TARGETS "")
foreach(src ${GRANMIX_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE granmix_engine HDF5::HDF5)
  list(APPEND GRANMIX_FUZZ_TARGETS ${name})
endforeach()
add_custom_target(fuzz_all DEPENDS ${GRANMIX_FUZZ_TARGETS})

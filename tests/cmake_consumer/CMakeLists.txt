# An outside project that uses an installed granmix: find_package(granmix) and granmix::granmix
# (check_install.sh installs granmix into a temporary prefix and builds this against it).
cmake_minimum_required(VERSION 3.25)
project(granmix_consumer CXX)
find_package(granmix 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE granmix::granmix)

enable_testing()
set(W1_DATA "" CACHE FILEPATH "a LAMMPS data file (tests/data/packed_w1.data.gz, uncompressed)")
add_test(NAME consumer_w1 COMMAND consumer ${W1_DATA})
# the installed CLI, as the package names it
add_test(NAME consumer_cli COMMAND ${granmix_EXECUTABLE} --version)
set_tests_properties(consumer_cli PROPERTIES PASS_REGULAR_EXPRESSION "${granmix_VERSION}")

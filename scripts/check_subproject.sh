#!/usr/bin/env bash
# Builds a minimal outside project that takes granmix in with add_subdirectory and links
# granmix::granmix: it reads a LAMMPS data file into a Snapshot, builds a System and
# evaluates the forces. Usage: scripts/check_subproject.sh [BUILD_DIR]  (a few minutes)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
mkdir -p "$work/src"
cat > "$work/src/CMakeLists.txt" <<CM
cmake_minimum_required(VERSION 3.25)
project(granmix_consumer CXX)
add_subdirectory("$root" granmix)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE granmix::granmix)
CM
cat > "$work/src/main.cpp" <<'CPP'
#include <cstdio>
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"
int main(int argc, char** argv) {
  if (argc < 2) return 2;
  granmix::System sys(granmix::read_lammps_data(argv[1]));
  sys.request_stats();
  sys.compute_forces();
  std::printf("%zu particles, %zu contacts\n", sys.particles.size(), sys.stats().contacts);
  return sys.stats().contacts > 0 ? 0 : 1;
}
CPP
cmake -S "$work/src" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DGRANMIX_WITH_PORES=OFF -DGRANMIX_WITH_SUNDIALS=OFF > "$work/configure.log"
cmake --build "$work/build" --target consumer > "$work/build.log"
gunzip -c "$root/tests/data/packed_w1.data.gz" > "$work/w1.data"
"$work/build/consumer" "$work/w1.data"
echo "add_subdirectory: ok ($work)"

#!/bin/sh
# Installs a configured and built granmix tree into a temporary prefix (cmake --install), then
# configures, builds and runs (ctest) the outside project tests/cmake_consumer against it with
# find_package(granmix), and imports the installed Python module when one was built.
# Usage: sh tests/cmake_consumer/check_install.sh BUILD_DIR [WORK_DIR]   (a minute or two)
# WORK_DIR is kept; without it a temporary one is made and removed.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
if [ $# -ge 2 ]; then
  work=$2; mkdir -p "$work"
else
  work=$(mktemp -d "${TMPDIR:-/tmp}/granmix_install.XXXXXX")
  trap 'rm -rf "$work"' EXIT INT TERM
fi
prefix="$work/prefix"
fail() { echo "check_install: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" > "$work/install.log" || { cat "$work/install.log"; fail "cmake --install failed"; }
[ -x "$prefix/bin/granmix" ] || fail "no bin/granmix in $prefix"
[ -f "$prefix/include/granmix/system.hpp" ] || fail "no headers in $prefix/include/granmix"
config=$(find "$prefix" -name granmixConfig.cmake | head -n 1)
[ -n "$config" ] || fail "no granmixConfig.cmake under $prefix"
[ -f "$(dirname "$config")/granmixConfigVersion.cmake" ] || fail "no granmixConfigVersion.cmake beside $config"

gunzip -c "$root/tests/data/packed_w1.data.gz" > "$work/w1.data"
cmake -S "$here" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" \
      -DW1_DATA="$work/w1.data" > "$work/configure.log" 2>&1 || { cat "$work/configure.log"; fail "configure failed"; }
cmake --build "$work/build" > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "build failed"; }
ctest --test-dir "$work/build" --output-on-failure || fail "the consumer's tests failed"

# the Python module, when the build has one: importable from the prefix alone
site=$(find "$prefix" -path '*/site-packages/granmix/__init__.py' | head -n 1)
if [ -f "$build/python/granmix/__init__.py" ]; then
  [ -n "$site" ] || fail "the build has the Python module but the install has none"
  py=$(sed -n 's/^Python_EXECUTABLE:FILEPATH=//p' "$build/CMakeCache.txt")
  PYTHONPATH="$(dirname "$(dirname "$site")")" PYTHONDONTWRITEBYTECODE=1 "${py:-python3}" - "$prefix" "$work/w1.data" <<'PY' || fail "the installed Python module does not work"
import sys
import granmix
assert granmix.__file__.startswith(sys.argv[1]), granmix.__file__
a = granmix.analyze(granmix.read_lammps_data(sys.argv[2]))
assert a["N"] == 1050 and a["C_star"] > 4, a["C_star"]
print(f"installed module {granmix.__file__}: W1 C* = {a['C_star']:.4f}")
PY
fi
echo "find_package(granmix) from an install: ok ($prefix)"

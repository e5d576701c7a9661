#!/usr/bin/env bash
# Do this machine's two CPUs share one physical core? (docs/performance.md, "Threads")
# Times bench/core_probe/core_probe.c (FMA throughput, no memory traffic) alone on CPU 0, then
# as two copies at once pinned to CPUs 0 and 1, interleaved for ROUNDS rounds, and prints the
# ratio (pair time / alone time) per round. Two physical cores: ~1.0. Two hardware threads of
# one core (SMT siblings): ~2.0 (they share the FMA units), the cost threads showed here on
# cache-resident systems. Needs an idle machine.
#   bash bench/core_probe/run.sh [ROUNDS=5] [SCALE=3]
set -euo pipefail
cd "$(dirname "$0")"
ROUNDS=${1:-5}
SCALE=${2:-3}
exe=$(mktemp -d)/core_probe
gcc -O2 -mavx2 -mfma -o "$exe" core_probe.c
echo "cpus: $(nproc); lscpu threads per core: $(lscpu | awk -F: '/Thread\(s\) per core/ {gsub(/ /, "", $2); print $2}')"
for r in $(seq 1 "$ROUNDS"); do
  alone=$(taskset -c 0 "$exe" "$SCALE" | cut -d' ' -f1)
  t0=$(mktemp); t1=$(mktemp)
  taskset -c 0 "$exe" "$SCALE" > "$t0" & p0=$!
  taskset -c 1 "$exe" "$SCALE" > "$t1" & p1=$!
  wait $p0 $p1
  a=$(cut -d' ' -f1 "$t0"); b=$(cut -d' ' -f1 "$t1")
  python3 -c "import sys; al, a, b = map(float, sys.argv[1:]); print('round %s: alone %.3f s, pair %.3f / %.3f s, ratio %.2f' % ('$r', al, a, b, max(a, b) / al))" "$alone" "$a" "$b"
  rm -f "$t0" "$t1"
done

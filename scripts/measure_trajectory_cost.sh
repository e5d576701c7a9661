#!/bin/sh
# The cost of output.trajectory_every (docs/user-guide.md, "Trajectories and ParaView"): the
# same small run with the trajectory off and on (every p-V sample, and every 100 t_c(AA)),
# interleaved ROUNDS times so that the machine's load falls on all of them alike. Prints one
# line per run: setting, wall and CPU seconds of the preparation + loading/unloading (run.json
# timings_s, cpu_timings_s), total wall seconds, frames, bytes of trajectory.h5 and of the two XDMF files.
#
# Usage: scripts/measure_trajectory_cost.sh GRANMIX_EXE [ROUNDS=3] > docs/data/trajectory_cost.log
set -eu
exe=$1
rounds=${2:-3}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
base="[mixture]
n_a = 500
n_b = 25
[protocol]
nu_states = [0.80]
remove_fines_state = false
bulk_modulus_crosscheck = false"
printf '# granmix %s, %s, %s rounds; config:\n' "$("$exe" --version)" "$(date -u +%Y-%m-%dT%H:%MZ)" "$rounds"
printf '%s\n' "$base" | sed 's/^/#   /'
echo "# setting trajectory_every_tc prepare_load_unload_wall_s prepare_load_unload_cpu_s total_wall_s frames trajectory_h5_bytes xdmf_bytes"
r=1
while [ "$r" -le "$rounds" ]; do
  for every in 0 10 100; do
    out="$dir/run_${r}_$every"
    cfg="$dir/cfg_$every.toml"
    printf '%s\n[output]\ntrajectory_every = %s\n' "$base" "$every" > "$cfg"
    "$exe" run "$cfg" --out "$out" --quiet > "$dir/log" 2>&1
    /usr/bin/python3 - "$out" "$every" <<'PY'
import json, os, sys
out, every = sys.argv[1], sys.argv[2]
info = json.load(open(os.path.join(out, "run.json")))
t = info["timings_s"]
h5 = os.path.join(out, "trajectory.h5")
frames, size, xsize = 0, 0, 0
if os.path.exists(h5):
    import h5py
    with h5py.File(h5, "r") as f:
        frames = f["particles/trajectory/position/time"].shape[0]
    size = os.path.getsize(h5)
    xsize = sum(os.path.getsize(os.path.join(out, x)) for x in ("trajectory.xdmf", "trajectory_box.xdmf"))
c = info["cpu_timings_s"]
print("%s %s %.3f %.3f %.3f %d %d %d" % ("on" if float(every) > 0 else "off", every,
      t["prepare_s"] + t["load_unload_s"], c["prepare_s"] + c["load_unload_s"], info["wall_s"], frames, size, xsize))
PY
    rm -rf "$out"
  done
  r=$((r + 1))
done

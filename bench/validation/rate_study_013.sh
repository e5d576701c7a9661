#!/usr/bin/env bash
# Rate, relaxation-tolerance and mass-scaling study at the paper's smallest size ratio
# (r_B/r_A = 0.133), on a reduced mixture: N_A = 200 and N_B = 4500 have the same size ratio
# and fines' volume fraction (Phi = 5%) as the paper's N_A = 1000, N_B = 22500, at a fifth of
# the cost (the full-size slowed run would take about 2.5 core-hours). Runs:
#   base   three seeds (the seed-to-seed scatter at this size),
#   slow   loading/unloading rate halved and FIRE tolerance 10x tighter (seed 1),
#   mass10 fines' mass scaled by 10 during the quasi-static stages (seed 1).
# Compare with scripts/compare_runs.py (docs/validation.md). Resumable: finished runs are kept.
#   bash bench/validation/rate_study_013.sh [OUT=runs/study013]   (GRANMIX=path/to/granmix)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/study013}
G=${GRANMIX:-build/release/granmix}
mkdir -p "$out" docs/data/study
base='[mixture]\nn_a = 200\nn_b = 4500\n'
printf "$base"'[sweep]\nn_b = [4500]\nseeds = [1, 2, 3]\njobs = 1\n' > "$out/base.toml"
$G sweep "$out/base.toml" --out "$out/base"
cp "$out/base/states.csv" docs/data/study/base_na200_nb4500.csv
run() {  # name, extra protocol lines
  [ -f "$out/$1/states.csv" ] || {
    printf "$base"'[protocol]\n'"$2" > "$out/$1.toml"
    $G run "$out/$1.toml" --out "$out/$1" --quiet > "$out/$1.log" 2>&1
  }
  cp "$out/$1/states.csv" "docs/data/study/$1_na200_nb4500.csv"
}
run slow 'strain_rate_tc = 5e-5\nrelax_force_tol = 1e-7\n'
run mass10 'mass_scaling = 10\n'

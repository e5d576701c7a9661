#!/usr/bin/env bash
# Rate, relaxation-tolerance and mass-scaling study (issue 3 "Validation"): the same mixtures
# as the paper sweep's seed-1 runs with (a) the loading/unloading rate halved and the FIRE
# tolerance tightened 10x, (b) the fines' mass scaled by 10. Compare K and C* with the
# seed-to-seed scatter of runs/paper (scripts/compare_runs.py).
#   bash bench/validation/rate_study.sh [OUT=runs/study]
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/study}
G=build/release/granmix
mkdir -p "$out"
for nb in ${NB_LIST:-50 400}; do
  printf '[mixture]\nn_b = %s\n[protocol]\nstrain_rate_tc = 5e-5\nrelax_force_tol = 1e-7\n' "$nb" > "$out/slow_nb$nb.toml"
  $G run "$out/slow_nb$nb.toml" --out "$out/slow_nb$nb" --quiet > "$out/slow_nb$nb.log" 2>&1
  printf '[mixture]\nn_b = %s\n[protocol]\nmass_scaling = 10\n' "$nb" > "$out/mass10_nb$nb.toml"
  $G run "$out/mass10_nb$nb.toml" --out "$out/mass10_nb$nb" --quiet > "$out/mass10_nb$nb.log" 2>&1
done

#!/usr/bin/env bash
# The paper-scale validation sweep in resumable pieces (docs/validation.md). Each piece is one
# `granmix sweep` call; kill it at any moment and rerun: finished runs are kept. At the end the
# finished runs of both seeds are tabled into docs/data/paper/states.csv (commit it).
#   bash bench/validation/run_paper.sh [OUT=runs/paper]      (GRANMIX=path/to/granmix)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/paper}
G=${GRANMIX:-build/release/granmix}
mkdir -p docs/data/paper
# 1. both seeds up to N_B = 4000, cheapest first (about 6 min on 2 cores, engine of bef2e03)
$G sweep examples/paper-seed2.toml --out "$out"
# 2. the whole N_B range, seed 1 (about 27 min; N_B = 22500 alone takes as long)
$G sweep examples/paper.toml --out "$out"
# 3. one table of every finished run, both seeds
sed -e 's/^seeds = .*/seeds = [1, 2]/' examples/paper.toml > "$out/all.toml"
$G sweep "$out/all.toml" --out "$out" --combine-only
cp "$out/states.csv" docs/data/paper/states.csv
/usr/bin/python3 scripts/sweep_timing.py "$out" --csv docs/data/paper/timings.csv

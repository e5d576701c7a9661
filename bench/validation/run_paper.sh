#!/usr/bin/env bash
# The paper-scale validation sweep in resumable pieces (docs/validation.md). Each piece is one
# `granmix sweep` call; kill it at any moment and rerun: finished runs are kept. After each
# piece the combined table is copied to docs/data/paper/states.csv (commit it).
#   bash bench/validation/run_paper.sh [OUT=runs/paper]
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/paper}
G=build/release/granmix
mkdir -p docs/data/paper
# 1. both seeds up to N_B = 4000, cheapest first (about an hour on 2 cores)
$G sweep examples/paper-seed2.toml --out "$out"
cp "$out/states.csv" docs/data/paper/states_seed12_upto4000.csv
# 2. the whole N_B range, seed 1 (the large N_B: hours)
$G sweep examples/paper.toml --out "$out"
cp "$out/states.csv" docs/data/paper/states.csv

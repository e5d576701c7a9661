#!/usr/bin/env bash
# The pores of the coarse skeleton against the fines and the bulk-modulus maximum
# (docs/pores.md "Pores and the optimal fine size"). Analyses every finished relaxed state of the
# sweep with `granmix pores --species A` (and `--species all` for the monodisperse runs), caches
# one JSON per state under CACHE (a rerun only analyses new states), and writes the tables to
# docs/data/pores/ and the figures to docs/figures/pore_study_*.png. Reads the sweep, never
# writes into it, so it can run while the sweep is adding states; rerun it when more arrive.
#   bash bench/validation/pore_study.sh [RUNS=runs/paper/runs] [CACHE=runs/pores-study]
# GRANMIX=path/to/granmix overrides the binary (default build/release/granmix).
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-runs/paper/runs}
cache=${2:-runs/pores-study}
G=${GRANMIX:-build/release/granmix}
"$G" pores --help | grep -q -- "--species" || { echo "pore_study: $G has no 'pores --species'" >&2; exit 1; }
/usr/bin/python3 scripts/pore_study.py --runs "$runs" --cache "$cache" --granmix "$G" \
  --data docs/data/pores --figures docs/figures --doc docs/pores.md

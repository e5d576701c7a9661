#!/usr/bin/env bash
# Speed/accuracy trade of the protocol's shortcuts (issue 4, "Integrators and the trade").
# A small system (N_A = 150, Phi = 5%) as monodisperse reference (N_B = 8, r_B/r_A = 0.98) and
# as mixture (N_B = 320, r_B/r_A = 0.286), states at nu = 0.72 and 0.80, one setting varied at a
# time from the defaults of docs/user-guide.md:
#   dt_fraction     1/10 1/20 1/50 1/100   (reference 1/100)
#   relax_force_tol 1e-4 1e-6 1e-8         (reference 1e-8)
#   mass_scaling    1 10 100 (mixture)     (reference 1)
#   strain_rate_tc  2e-4 1e-4 5e-5         (reference 5e-5)
#   skin            0.1 0.4 1.0            (reference 0.4)
#   seed            1 2 3 (mixture, defaults): the packing-to-packing scatter the above compare with
#   dtmax: dt_fraction 0.15 0.2 (mixture; the config refuses dt_fraction > 0.2; beyond that see
#          Extremes.StabilityLimitOfTheDriver in tests/protocol/test_extremes.cpp)
# Runs go to runs/accuracy/<name>/ and are resumable (a run whose states.csv exists is skipped);
# runs at the default value of a setting are one shared run (<sys>_default).
# Then scripts/accuracy_report.py writes docs/data/accuracy/accuracy.csv and prints the table.
#   bash bench/validation/accuracy.sh                 # everything (hours on 2 loaded cores)
#   STUDIES="dt mass" SYSTEMS="mix" bash bench/validation/accuracy.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${BIN:-build/release/granmix}
OUT=${OUT:-runs/accuracy}
STUDIES=${STUDIES:-"dt mass rate tol skin dtmax seed"}
SYSTEMS=${SYSTEMS:-"mix mono"}
mkdir -p "$OUT"

nb_of() { case "$1" in mono) echo 8 ;; mix) echo 320 ;; esac; }

# run NAME SYS [key = value ...]: one protocol run with extra [protocol] lines.
run() {
  local name=$1 sys=$2; shift 2
  local dir="$OUT/$name"
  if [[ -f "$dir/states.csv" ]]; then echo "skip $name (done)"; return 0; fi
  mkdir -p "$dir"
  {
    echo "[mixture]"
    echo "n_a = 150"
    echo "n_b = $(nb_of "$sys")"
    echo "phi = 0.05"
    local seed=1 kv
    for kv in "$@"; do [[ $kv == seed* ]] && seed=${kv#seed = }; done
    echo "seed = $seed"
    echo "[protocol]"
    echo "nu_states = [0.72, 0.80]"
    for kv in "$@"; do [[ $kv == seed* ]] || echo "$kv"; done
  } > "$dir.toml"
  echo "run $name: $*"
  local t0=$SECONDS
  if ! "$BIN" run "$dir.toml" --out "$dir" --quiet > "$dir.log" 2>&1; then
    echo "  FAILED (see $dir.log)"; tail -3 "$dir.log" || true
  fi
  echo "  $((SECONDS - t0)) s"
}

for sys in $SYSTEMS; do
  run "${sys}_default" "$sys"        # dt 1/50, tol 1e-6, mass 1, rate 1e-4, skin 0.4
  for study in $STUDIES; do
    case $study in
      dt)   for v in 10 20 100; do run "${sys}_dt_$v" "$sys" "dt_fraction = $(python3 -c "print(1/$v)")"; done ;;
      mass) [[ $sys == mix ]] && for v in 10 100; do run "${sys}_mass_$v" "$sys" "mass_scaling = $v"; done ;;
      rate) for v in 2e-4 5e-5; do run "${sys}_rate_$v" "$sys" "strain_rate_tc = $v"; done ;;
      tol)  for v in 1e-4 1e-8; do run "${sys}_tol_$v" "$sys" "relax_force_tol = $v"; done ;;
      skin) for v in 0.1 1.0; do run "${sys}_skin_$v" "$sys" "skin = $v"; done ;;
      seed) [[ $sys == mix ]] && for v in 2 3; do run "${sys}_seed_$v" "$sys" "seed = $v"; done ;;
      dtmax) [[ $sys == mix ]] && for v in 0.15 0.2; do
               # an unstable run leaves no states.csv: it is recorded by its log, not rerun
               [[ -f "$OUT/${sys}_dtmax_$v.log" ]] && grep -q "unstable" "$OUT/${sys}_dtmax_$v.log" && continue
               run "${sys}_dtmax_$v" "$sys" "dt_fraction = $v"; done ;;
    esac
  done
done

/usr/bin/python3 scripts/accuracy_report.py --runs "$OUT" --csv docs/data/accuracy/accuracy.csv

#!/bin/bash
# Submits a granmix sweep to Slurm: one array task per grid point that is not finished yet
# (sweep_array.sbatch), then the combine step (combine.sbatch) as a job that starts when every
# task has ended (--dependency=afterany), whether it finished or not. Run it again after a
# task was cancelled or its node lost: it submits only the unfinished points, and each resumes
# from its last checkpoint.
#   examples/slurm/submit.sh CONFIG OUT [SBATCH OPTIONS...]
# SBATCH OPTIONS go to every job (e.g. --partition=short --time=02:00:00 --cpus-per-task=4).
# Prints the two job ids ("array JOBID" and "combine JOBID"). The granmix executable: $GRANMIX,
# else `granmix` on PATH (exported to the jobs). Job output: OUT/slurm/<job name>-<id>.out.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: submit.sh CONFIG OUT [SBATCH OPTIONS...]" >&2
  exit 2
fi
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
config=$(realpath "$1")
mkdir -p "$2"
out=$(realpath "$2")
shift 2
export GRANMIX=${GRANMIX:-granmix}
# the points still to do, as --list numbers them (a bad CONFIG stops here, before any job)
listing=$("$GRANMIX" sweep "$config" --out "$out" --list)
todo=$(awk '$NF != "status=finished" { printf "%s%s", sep, $1; sep = "," }' <<<"$listing")
mkdir -p "$out/slurm"
dep=()
if [ -n "$todo" ]; then
  array=$(sbatch --parsable --array="$todo" --output="$out/slurm/%x-%A_%a.out" "$@" \
    "$here/sweep_array.sbatch" "$config" "$out")
  array=${array%%;*}  # --parsable prints JOBID[;CLUSTER]
  echo "array $array"
  dep=(--dependency="afterany:$array")
else
  echo "every point of the grid is finished: only the combine step"
fi
combine=$(sbatch --parsable "${dep[@]}" --output="$out/slurm/%x-%j.out" "$@" \
  "$here/combine.sbatch" "$config" "$out")
echo "combine ${combine%%;*}"

#!/bin/bash
# The combine step of a granmix sweep on Slurm: tables every finished run of the grid into
# OUT/states.csv and names the points that are not finished (resubmit them with submit.sh).
# submit.sh submits it after the array (--dependency=afterany:ARRAY_JOB_ID).
#   sbatch --dependency=afterany:JOBID combine.sbatch CONFIG OUT
#SBATCH --job-name=granmix-combine
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: sbatch combine.sbatch CONFIG OUT" >&2
  exit 2
fi
exec "${GRANMIX:-granmix}" sweep "$1" --out "$2" --combine-only

#!/bin/bash
# One grid point of a granmix sweep per task of a Slurm job array: task I runs
#   granmix sweep CONFIG --out OUT --point I
# which resumes the point's run directory (OUT/runs/nb<N_B>_seed<SEED>, or named by the keys of
# sweep.grid / sweep.points: OUT/runs/x_s0.1_seed<SEED>) when an earlier task was
# killed, and does nothing when it is finished. submit.sh submits it with the right --array.
#   sbatch --array=0-3 [--cpus-per-task=N] sweep_array.sbatch CONFIG OUT
# The granmix executable: $GRANMIX, else `granmix` on PATH. With --cpus-per-task the run gets
# --threads $SLURM_CPUS_PER_TASK.
#SBATCH --job-name=granmix-sweep
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: sbatch --array=... sweep_array.sbatch CONFIG OUT" >&2
  exit 2
fi
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "sweep_array.sbatch: SLURM_ARRAY_TASK_ID is not set: submit it with sbatch --array=..." >&2
  exit 2
fi
threads=()
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then threads=(--threads "$SLURM_CPUS_PER_TASK"); fi
echo "granmix-sweep: task $SLURM_ARRAY_TASK_ID of job $SLURM_ARRAY_JOB_ID on $(hostname)"
# exec: a scancel (SIGTERM) reaches granmix itself, and its run with it
exec "${GRANMIX:-granmix}" sweep "$1" --out "$2" --point "$SLURM_ARRAY_TASK_ID" "${threads[@]}"

#!/bin/bash
# A sweep of hopper openings as a Slurm job array: task I runs shard I of 8 (one point each),
# every task writes into the same sweep folder, and `impulse merge openings` combines them once
# the array has finished. Submit with:  sbatch tools/slurm/sweep-array.sh
# IMPULSE (the binary), OUT (the sweep folder) and EXTRA (more options, e.g. --set ...) may be
# set in the environment (sbatch --export=ALL,...); tests/slurm/test_slurm.sh does so.
#SBATCH --job-name=impulse-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --output=impulse-sweep-%A_%a.log
set -euo pipefail
IMPULSE=${IMPULSE:-impulse}
OUT=${OUT:-openings}
# shellcheck disable=SC2086  # EXTRA is a list of options
"$IMPULSE" sweep --vary hopper.opening=3,4,5,6,7,8,9,10 --jobs 1 \
    --shard "${SLURM_ARRAY_TASK_ID}/8" --out "$OUT" -q ${EXTRA:-}

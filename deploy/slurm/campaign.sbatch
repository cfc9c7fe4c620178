#!/bin/bash
# A quadnav campaign as a SLURM job array: task K of N runs shard K/N (`--shard auto` reads
# SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT). Submit it with
# deploy/slurm/submit.sh, which also queues the merge. A task that is preempted or requeued
# runs the same command again and resumes its shard where it stopped.
#
# Change the array size (--array=1-N) and CAMPAIGN to your campaign; every task must get the
# same CAMPAIGN, only the shard differs.
#SBATCH --job-name=quadnav-campaign
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --mem=1G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=quadnav-campaign-%A_%a.out
set -euo pipefail

CAMPAIGN=${CAMPAIGN:-"--family mixed --count 5000 --controllers se3,vrf --seed 1"}
OUT=${OUT:-campaign}
QUADNAV=${QUADNAV:-quadnav}

# shellcheck disable=SC2086 # CAMPAIGN holds several arguments
"$QUADNAV" campaign $CAMPAIGN \
  --shard auto \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --no-report --quiet \
  --out "$OUT/shard-${SLURM_ARRAY_TASK_ID}"

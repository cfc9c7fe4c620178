#!/bin/bash
# Submits the campaign array (campaign.sbatch) and a merge job that starts when every task has
# succeeded; the merged campaign (flights.csv, campaign.json, campaign.html) is in $OUT/merged.
#
#   CAMPAIGN="--family warehouse --count 2000 --controllers se3,imp,srf,vrf --seed 7" \
#     OUT=/scratch/$USER/warehouse deploy/slurm/submit.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
export CAMPAIGN=${CAMPAIGN:-"--family mixed --count 5000 --controllers se3,vrf --seed 1"}
export OUT=${OUT:-campaign}
QUADNAV=${QUADNAV:-quadnav}
mkdir -p "$OUT"
array=$(sbatch --parsable --export=ALL "$here/campaign.sbatch")
echo "campaign array: job $array"
merge=$(sbatch --parsable --dependency="afterok:${array}" --job-name=quadnav-merge \
  --cpus-per-task=1 --time=00:30:00 --output="quadnav-merge-%j.out" \
  --wrap "\"$QUADNAV\" merge \"$OUT\"/shard-* --out \"$OUT/merged\"")
echo "merge: job $merge (after $array); results in $OUT/merged"

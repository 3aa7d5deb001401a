#!/usr/bin/env bash
# Merge the parts of a sharded sweep once every array task has finished (submit it with
# --dependency=afterok:ARRAY_JOB_ID, as submit.sh does). Writes $OUT (default sweep.csv),
# and $PLOT and $SUMMARY when set.
#SBATCH --job-name=wishbone-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail
PARTS="${PARTS:-parts}"
WISHBONE="${WISHBONE:-wishbone}"
args=(--csv "${OUT:-sweep.csv}")
[ -n "${PLOT:-}" ] && args+=(--plot "$PLOT")
[ -n "${SUMMARY:-}" ] && args+=(--summary "$SUMMARY")
exec "$WISHBONE" merge "$PARTS"/part-*.csv "${args[@]}"

#!/usr/bin/env bash
# One shard of a wishbone sweep per array task: task I of N runs the points whose index is
# I modulo N and writes $PARTS/part-I.csv with its manifest. Submit with --array=0-(N-1)
# (a contiguous range from 0: the shard count is SLURM_ARRAY_TASK_COUNT), or use submit.sh.
#
#   SCENE=scenes/seed002_sweep.toml sbatch --array=0-3 scripts/slurm/sweep_array.sbatch
#
# Environment: SCENE (required), PARTS (default parts), WISHBONE (default: wishbone on PATH),
# SETS (optional extra arguments, e.g. "--set sim.duration_s=2").
#SBATCH --job-name=wishbone-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
: "${SCENE:?set SCENE to the scene file}"
PARTS="${PARTS:-parts}"
WISHBONE="${WISHBONE:-wishbone}"
i="${SLURM_ARRAY_TASK_ID:?run as an array job (--array=0-N)}"
n="${SLURM_ARRAY_TASK_COUNT:?run as an array job (--array=0-N)}"
mkdir -p "$PARTS"
# shellcheck disable=SC2086
exec "$WISHBONE" sweep "$SCENE" ${SETS:-} --shard "$i/$n" --csv "$PARTS/part-$i.csv" \
    --threads "${SLURM_CPUS_PER_TASK:-1}"

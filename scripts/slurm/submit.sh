#!/usr/bin/env bash
# Submit a sharded sweep to Slurm: an array of N shards, then a merge that waits for all of
# them (afterok). Prints the two job ids.
#
#   scripts/slurm/submit.sh SCENE N [sbatch options…]
#   e.g. PARTS=parts OUT=sweep.csv scripts/slurm/submit.sh scenes/seed002_sweep.toml 4 -p short
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: $0 SCENE SHARDS [sbatch options…]" >&2
    exit 2
fi
scene="$1"; n="$2"; shift 2
here="$(cd "$(dirname "$0")" && pwd)"
export SCENE="$scene"
array=$(sbatch --parsable --export=ALL --array="0-$((n - 1))" "$@" "$here/sweep_array.sbatch")
array="${array%%;*}"
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" "$@" "$here/merge.sbatch")
echo "array job $array ($n shards), merge job ${merge%%;*}"

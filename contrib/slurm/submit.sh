#!/bin/bash
# Submits SCENE as an N-task job array and a merge job that runs once every task succeeded
# (sbatch --dependency=afterok). Prints the two job ids.
#   contrib/slurm/submit.sh SCENE OUT [N] [render flags...]
# Size N first: `maglev-bif render SCENE --dry-run --target-time 1h` suggests a shard count.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
scene="$1" out="$2" n="${3:-8}"
shift $(( $# < 3 ? $# : 3 ))
export SCENE="$scene" OUT="$out" RENDER_ARGS="$*"
array=$(sbatch --parsable --array=0-$((n - 1)) --export=ALL "$here/array.sbatch")
merge=$(sbatch --parsable --dependency=afterok:"$array" --export=ALL "$here/merge.sbatch")
echo "array $array merge $merge"

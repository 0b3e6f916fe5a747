#!/bin/bash
# One shard of a maglev-bif scene per array task: task I of N computes part I of N of the
# sweep into $OUT/<output>.shards/ (maglev-bif reads SLURM_ARRAY_TASK_ID, _MIN and _COUNT).
# Submit through submit.sh, which chains the merge job; or by hand:
#   sbatch --array=0-7 --export=ALL,SCENE=scene.toml,OUT=out array.sbatch
#SBATCH --job-name=maglev-bif-shard
#SBATCH --cpus-per-task=1
#SBATCH --output=maglev-bif-shard-%A_%a.log
set -euo pipefail
: "${SCENE:?set SCENE to the scene file}" "${OUT:?set OUT to the output folder}"
BIN="${MAGLEV_BIF:-maglev-bif}"
# Extra render flags (e.g. "--backend cpu --set plot.x.steps=100") in RENDER_ARGS.
# shellcheck disable=SC2086
exec "$BIN" render "$SCENE" --out "$OUT" ${RENDER_ARGS:-}

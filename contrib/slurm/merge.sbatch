#!/bin/bash
# Joins the shards that array.sbatch wrote into the figure and data of a single run; exits 2
# (and the job fails) naming any missing, corrupt or foreign shard.
#SBATCH --job-name=maglev-bif-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=maglev-bif-merge-%j.log
set -euo pipefail
: "${OUT:?set OUT to the output folder}"
exec "${MAGLEV_BIF:-maglev-bif}" merge "$OUT"

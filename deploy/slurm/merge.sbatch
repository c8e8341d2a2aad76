#!/bin/bash
# Merges the N shard stores of build-array.sbatch into $GRASPDB_STORES/grasps. Submitted by
# submit.sh with --dependency=afterok on the array, so it runs only when every shard
# succeeded (`graspdb build` exits 3 when some input failed; use afterany to merge anyway).
#   GRASPDB_SHARDS  N, the array's size (required)
#   GRASPDB, GRASPDB_STORES as in build-array.sbatch
#SBATCH --job-name=graspdb-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=graspdb-merge-%j.out
set -euo pipefail
GRASPDB=${GRASPDB:-graspdb}
GRASPDB_STORES=${GRASPDB_STORES:-/data/stores}
: "${GRASPDB_SHARDS:?set GRASPDB_SHARDS to the number of shards}"
shards=()
for ((i = 0; i < GRASPDB_SHARDS; i++)); do
  shards+=("$GRASPDB_STORES/shard-$i")
done
exec "$GRASPDB" merge --into "$GRASPDB_STORES/grasps" "${shards[@]}"

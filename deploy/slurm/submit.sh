#!/bin/bash
# Submits the catalogue build: an array of N shard builds, then the merge, which waits for
# every shard (afterok). Prints the two job ids, "BUILD MERGE".
#   deploy/slurm/submit.sh N [extra sbatch options...]
# Settings: the GRASPDB_* variables of build-array.sbatch, exported to both jobs.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
n=${1:?usage: submit.sh N [sbatch options...]}
shift
build=$(sbatch --parsable --array="0-$((n - 1))" "$@" "$here/build-array.sbatch")
build=${build%%;*}
merge=$(GRASPDB_SHARDS=$n sbatch --parsable --dependency="afterok:$build" "$@" "$here/merge.sbatch")
merge=${merge%%;*}
echo "$build $merge"

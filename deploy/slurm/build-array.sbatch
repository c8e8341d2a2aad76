#!/bin/bash
# graspdb catalogue build, one Slurm array task per shard:
#   sbatch --array=0-3 build-array.sbatch
# Task I of N (N = the array's size, SLURM_ARRAY_TASK_COUNT) builds the objects that the
# cost-balanced partition gives shard I (`graspdb build --shard I/N`) into its own store,
# $GRASPDB_STORES/shard-I. submit.sh submits this array and the dependent merge job.
#
# Settings (environment, exported to the job by sbatch):
#   GRASPDB            the graspdb binary            (default: graspdb on PATH)
#   GRASPDB_OBJECTS    meshes, a file or a directory (default: /data/meshes)
#   GRASPDB_HAND       hand file                     (default: /data/hands/sah.toml)
#   GRASPDB_STORES     where the shard stores go     (default: /data/stores)
#   GRASPDB_BUILD_ARGS more build flags, for example "--preshape cylindrical --samples 500"
#SBATCH --job-name=graspdb-build
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=graspdb-build-%A_%a.out
set -euo pipefail
GRASPDB=${GRASPDB:-graspdb}
GRASPDB_OBJECTS=${GRASPDB_OBJECTS:-/data/meshes}
GRASPDB_HAND=${GRASPDB_HAND:-/data/hands/sah.toml}
GRASPDB_STORES=${GRASPDB_STORES:-/data/stores}
read -r -a extra <<< "${GRASPDB_BUILD_ARGS:-}"
: "${SLURM_ARRAY_TASK_ID:?run this as a job array: sbatch --array=0-(N-1) build-array.sbatch}"
: "${SLURM_ARRAY_TASK_COUNT:?run this as a job array}"
mkdir -p "$GRASPDB_STORES"
# --checkpoint-every: a task preempted or past --time resumes from its last checkpoint when
# requeued, and the nightly rerun rebuilds only what changed in the shard.
exec "$GRASPDB" build \
  --store "$GRASPDB_STORES/shard-$SLURM_ARRAY_TASK_ID" \
  --objects "$GRASPDB_OBJECTS" \
  --hand "$GRASPDB_HAND" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --checkpoint-every 16 \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
  "${extra[@]}"

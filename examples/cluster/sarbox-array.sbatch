#!/bin/sh
#SBATCH --job-name=sarbox-shards
#SBATCH --array=0-7
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=sarbox-shards-%A_%a.log
#
# A sarbox study as a Slurm job array: array task K runs shard K of SHARDS into
# $SHARED/$STUDY/shard-K (docs/cluster.md). Submit from the repository root, the experiment
# and its flags after the script:
#
#   export SHARED=/scratch/$USER SARBOX=$PWD/target/release/sarbox
#   jid=$(sbatch --parsable examples/cluster/sarbox-array.sbatch compare --sim 3d --seeds 100 --no-figures)
#   sbatch --dependency=afterok:$jid examples/cluster/sarbox-merge.sbatch
#
# SHARDS (default 8) must equal the array size: for 100 shards
#   SHARDS=100 sbatch --parsable --array=0-99 examples/cluster/sarbox-array.sbatch ...
# A failed or killed task is re-run with the same arguments and SHARDS, e.g.
#   SHARDS=100 sbatch --array=3,17 examples/cluster/sarbox-array.sbatch compare --sim 3d ...
# and resumes from the jobs it had finished.
#
# Environment (sbatch passes the submitting shell's): SHARED (required: a folder every node
# sees), STUDY (default `study`), SHARDS, SARBOX (the binary, default `sarbox` on PATH).
set -eu
: "${SHARED:?set SHARED to a folder that every node mounts (shared storage)}"
K=${SLURM_ARRAY_TASK_ID:?run this as a Slurm array job: sbatch --array=0-(SHARDS-1) ...}
SHARDS=${SHARDS:-8}
if [ -n "${SLURM_ARRAY_TASK_MAX:-}" ] && [ "$SLURM_ARRAY_TASK_MAX" -ge "$SHARDS" ]; then
    echo "sarbox-array.sbatch: the array goes up to $SLURM_ARRAY_TASK_MAX but SHARDS=$SHARDS; set SHARDS to the array size" >&2
    exit 2
fi
# One thread per allocated CPU (one by default: one shard per CPU is the cheapest layout).
export SARBOX_JOBS="${SLURM_CPUS_PER_TASK:-1}"
# Slurm runs a copy of this script from its spool folder: find the task script from the
# folder sbatch was called in (the repository root), unless SARBOX_CLUSTER says where it is.
here=${SARBOX_CLUSTER:-${SLURM_SUBMIT_DIR:-.}/examples/cluster}
exec sh "$here/shard-task.sh" "$K" "$SHARDS" "$SHARED/${STUDY:-study}" "$@"

#!/bin/sh
#SBATCH --job-name=sarbox-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --kill-on-invalid-dep=yes
#SBATCH --output=sarbox-merge-%j.log
#
# The final step of a study run by sarbox-array.sbatch: joins $SHARED/$STUDY/shard-* into
# $SHARED/$STUDY/merged. Submit it to start once every array task succeeded:
#
#   sbatch --dependency=afterok:$jid examples/cluster/sarbox-merge.sbatch
#
# With the same SHARED, STUDY, SHARDS and SARBOX as the array. If a task fails, Slurm cancels
# this job (--kill-on-invalid-dep); re-run the failed tasks, then submit it again with
# afterok on the re-run (or run examples/cluster/merge-shards.sh by hand).
set -eu
: "${SHARED:?set SHARED to the folder the array wrote to}"
here=${SARBOX_CLUSTER:-${SLURM_SUBMIT_DIR:-.}/examples/cluster}
exec sh "$here/merge-shards.sh" "${SHARDS:-8}" "$SHARED/${STUDY:-study}"

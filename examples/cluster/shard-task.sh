#!/bin/sh
# One shard of a sarbox study: the command every cluster task runs (a Slurm array task,
# a Kubernetes Indexed Job pod) and what tests/cluster_shards.rs runs for every K.
#
#   shard-task.sh K N OUT EXPERIMENT [FLAGS...]
#
#   K           this task's shard, 0..N-1 (shards count from 0: $SLURM_ARRAY_TASK_ID,
#               $JOB_COMPLETION_INDEX)
#   N           how many shards the study has (the same for every task)
#   OUT         the study folder on shared storage; this task writes OUT/shard-K
#   EXPERIMENT  sweep, compare or frontier, then its flags (the same for every task;
#               not --shard, --out, --jobs or --force, which this script sets)
#
# Environment: SARBOX, the sarbox binary (default: `sarbox` on PATH); SARBOX_JOBS, worker
# threads (default 1).
#
# Safe to run again after a failure: a finished OUT/shard-K (written atomically, so it
# exists only complete) is left alone; an unfinished one resumes from the journal
# OUT/.shard-K.jobs.jsonl that sarbox keeps of every finished job (docs/cluster.md).
set -eu

fail() {
    echo "shard-task.sh: $*" >&2
    exit 2
}

[ "$#" -ge 4 ] || fail "usage: shard-task.sh K N OUT EXPERIMENT [FLAGS...]"
k=$1
n=$2
out=$3
shift 3
case $k in '' | *[!0-9]* | 0?*) fail "K must be a shard number 0..N-1 (no leading zeros), got '$k'" ;; esac
case $n in '' | *[!0-9]* | 0*) fail "N must be a number of shards >= 1 (no leading zeros), got '$n'" ;; esac
if [ "$k" -ge "$n" ]; then
    fail "shard $k/$n: needs 0 <= K < N (shards count from 0: K = 0..$((n - 1)))"
fi
case $1 in sweep | compare | frontier) ;; *) fail "EXPERIMENT must be sweep, compare or frontier, got '$1'" ;; esac
for a in "$@"; do
    case $a in
        --shard | --shard=* | --out | --out=* | -o | -o?* | --jobs | --jobs=* | -j | -j?* | --force)
            fail "$a: this script sets --shard, --out and --jobs itself (SARBOX_JOBS for threads)" ;;
    esac
done

dir=$out/shard-$k
if [ -f "$dir/experiment.ron" ] && [ -f "$dir/records.jsonl" ]; then
    # Finished by an earlier attempt. It must be this shard of this shard count; a folder of
    # another spec with the same shard is caught by `sarbox merge` (it refuses other specs).
    if tr -d ' \n' <"$dir/experiment.ron" | grep -q "shard:Some((index:$k,count:$n,))"; then
        echo "shard $k/$n: $dir is already finished; nothing to do" >&2
        exit 0
    fi
    fail "$dir holds another shard or study (not shard $k/$n); choose another OUT or remove it"
fi
mkdir -p "$out"
exec "${SARBOX:-sarbox}" "$@" --shard "$k/$n" --jobs "${SARBOX_JOBS:-1}" --out "$dir"

#!/bin/sh
# The final step of a sharded sarbox study: joins OUT/shard-0 ... OUT/shard-(N-1) into
# OUT/merged (tables and figures of the whole study). Run it once every shard task succeeded.
#
#   merge-shards.sh N OUT [MERGE-FLAGS...]      (e.g. --partial to merge the shards present)
#
# Environment: SARBOX, the sarbox binary (default: `sarbox` on PATH).
#
# `sarbox merge` refuses folders of another spec or sarbox version, a job present twice with
# different results, and (without --partial) a set with jobs missing. Running this again
# replaces OUT/merged (it is rebuilt from the shard folders alone).
set -eu

fail() {
    echo "merge-shards.sh: $*" >&2
    exit 2
}

[ "$#" -ge 2 ] || fail "usage: merge-shards.sh N OUT [MERGE-FLAGS...]"
n=$1
out=$2
shift 2
case $n in '' | *[!0-9]* | 0*) fail "N must be a number of shards >= 1 (no leading zeros), got '$n'" ;; esac

partial=no
for a in "$@"; do [ "$a" = --partial ] && partial=yes; done
missing=
k=$((n - 1))
while [ "$k" -ge 0 ]; do
    if [ -f "$out/shard-$k/records.jsonl" ]; then
        set -- "$out/shard-$k" "$@"
    else
        missing=$k${missing:+,$missing}
    fi
    k=$((k - 1))
done
if [ -n "$missing" ]; then
    [ "$partial" = yes ] || fail "not finished under $out: shard(s) $missing of 0..$((n - 1)) (re-run those tasks, e.g. sbatch --array=$missing ...; or pass --partial)"
    echo "merge-shards.sh: warning: shard(s) $missing of 0..$((n - 1)) missing (--partial)" >&2
fi
"${SARBOX:-sarbox}" merge "$@" --out "$out/merged" --force
echo "merge-shards.sh: $(wc -l <"$out/merged/records.jsonl" | tr -d ' ') records of $n shards in $out/merged" >&2

#!/bin/sh
# Wall time of one sarbox study split into 1, 2 and 4 shards on this machine, each shard its own
# process with one thread (as one cluster task per CPU would run it), all shards at once; then
# the merge step, and the start-up cost of a task (a shard with no job). Besides the wall time
# it prints the CPU time (user + system) of each shard's processes: on a machine that others
# use at the same time the wall time is inflated, the CPU time much less. docs/cluster.md has
# the table this printed.
#
#   examples/cluster/scaling.sh [REPEATS] [STUDY...]
#
# Default study: compare --sim 3d --seeds 10 --no-figures (4 bundled worlds x 4 planners x 10
# seeds = 160 missions). Prints the best of REPEATS (default 1) runs for each shard count.
# Needs GNU date (+%N). Environment: SARBOX (default target/release/sarbox), SCALING_DIR (the
# scratch folder, default a new one under /tmp; removed at the end unless given).
set -eu
here=$(dirname "$0")
SARBOX=${SARBOX:-target/release/sarbox}
export SARBOX
reps=${1:-1}
[ "$#" -gt 0 ] && shift
[ "$#" -gt 0 ] || set -- compare --sim 3d --seeds 10 --no-figures
work=${SCALING_DIR:-$(mktemp -d /tmp/sarbox-scaling.XXXXXX)}
now() { date +%s.%N; }
case $(now) in *N*) echo "scaling.sh: needs GNU date (date +%s.%N)" >&2; exit 2 ;; esac
secs() { echo "$1 $2" | awk '{ printf "%.2f", $2 - $1 }'; }
# CPU seconds (user + system) of a task's processes, from the second line of `times`.
cpu() { awk 'NR == 2 { t = 0; for (i = 1; i <= 2; i++) { split($i, a, "m"); sub("s", "", a[2]); t += a[1] * 60 + a[2] } printf "%.2f", t }' "$1"; }
best() { if [ -z "$1" ]; then echo "$2"; else echo "$1 $2" | awk '{ print ($2 < $1) ? $2 : $1 }'; fi; }

echo "study: sarbox $*"
echo "machine: $(nproc) CPUs, load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
t1=
c1=
for n in 1 2 4; do
    wall=''
    merge=''
    r=0
    while [ "$r" -lt "$reps" ]; do
        rm -rf "$work/n$n"
        t0=$(now)
        k=0
        while [ "$k" -lt "$n" ]; do
            (
                sh "$here/shard-task.sh" "$k" "$n" "$work/n$n" "$@" >/dev/null 2>"$work/n$n-$k.log"
                times >"$work/n$n-$k.times"
            ) &
            k=$((k + 1))
        done
        wait
        t=$(secs "$t0" "$(now)")
        k=0
        most=0
        sum=0
        while [ "$k" -lt "$n" ]; do
            [ -f "$work/n$n/shard-$k/records.jsonl" ] || { cat "$work/n$n-$k.log" >&2; exit 1; }
            c=$(cpu "$work/n$n-$k.times")
            most=$(echo "$most $c" | awk '{ print ($2 > $1) ? $2 : $1 }')
            sum=$(echo "$sum $c" | awk '{ printf "%.2f", $1 + $2 }')
            k=$((k + 1))
        done
        t0=$(now)
        sh "$here/merge-shards.sh" "$n" "$work/n$n" >/dev/null 2>&1
        m=$(secs "$t0" "$(now)")
        # The repeat with the shortest wall time is reported, with its CPU times.
        if [ -z "$wall" ] || [ "$(echo "$t $wall" | awk '{ print ($1 < $2) }')" = 1 ]; then
            cpu_max=$most
            cpu_sum=$sum
        fi
        wall=$(best "$wall" "$t")
        merge=$(best "$merge" "$m")
        r=$((r + 1))
    done
    [ -n "$t1" ] || { t1=$wall; c1=$cpu_sum; }
    jobs=$(wc -l <"$work/n$n/merged/records.jsonl" | tr -d ' ')
    echo "shards $n: $jobs jobs, shards' wall $wall s (speed-up $(echo "$t1 $wall" | awk '{ printf "%.2f", $1 / $2 }')), CPU of the longest shard $cpu_max s, of all shards $cpu_sum s, merge $merge s"
done
# Start-up of one task: a shard that gets no job (K >= the job count), same study.
jobs=$(wc -l <"$work/n1/merged/records.jsonl" | tr -d ' ')
t0=$(now)
sh "$here/shard-task.sh" "$jobs" "$((jobs + 1))" "$work/empty" "$@" >/dev/null 2>"$work/empty.log" || { cat "$work/empty.log" >&2; exit 1; }
echo "start-up of one task (a shard with no job): $(secs "$t0" "$(now)") s"
echo "mean job time (1 shard): wall $(echo "$t1 $jobs" | awk '{ printf "%.3f", $1 / $2 }') s, CPU $(echo "$c1 $jobs" | awk '{ printf "%.3f", $1 / $2 }') s"
[ -n "${SCALING_DIR:-}" ] || rm -rf "$work"

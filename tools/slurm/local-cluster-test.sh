#!/usr/bin/env bash
# A sharded campaign on a real Slurm cluster of one node, on this machine.
#
#   tools/slurm/local-cluster-test.sh [BIN]   # BIN: default target/release/hybrid-robot
#
# Installs slurm-wlm, munge and jq from Debian when missing (as root),
# starts munged, slurmctld and slurmd on the loopback address with a
# generated one-node configuration (2 CPUs; every key, socket, state,
# spool, pid and log file under a temporary directory), then:
#
# 1. runs the campaign unsharded in one process (every core), timed;
# 2. submits it through tools/slurm/submit.sh as an array of 8 shards and
#    the merge that depends on it, waits (time limit), and checks that
#    merged.json equals the unsharded report but for wall times;
# 3. submits it again with task 3 killed (SIGKILL to its campaign process
#    right after its start): checks
#    that the task failed, that Slurm cancelled the merge that depended on
#    it, that the merge run by hand refuses with exit 2 naming shard 3/8 and
#    writes nothing, and that re-running shard 3 alone (`submit.sh rerun`,
#    sbatch --array=3) lets the merge succeed with the unsharded report;
# 4. runs a parameter study unsharded (`cycle spec/walker.toml --sweep
#    slope=0.009:0.017:0.001 --segment 2 --json`: 9 grid points in 5
#    segments), submits it as an array of 4 shards and its merge
#    (`submit.sh sweep`) and checks that merged.json equals the unsharded
#    report byte for byte.
#
# It stops the daemons it started by their pids, on failure too, and
# removes the temporary directory. Its last line is the summary: the shard
# count, the equality checks and the throughput ratio (paths per second of
# the array, from its submission to the end of its last task, over those
# of the one process).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
here="$root/tools/slurm"
SHARDS=8
SWEEP_SHARDS=4
SWEEP=(spec/walker.toml --edge heel_strike --sweep slope=0.009:0.017:0.001 --segment 2)
CAMPAIGN=(--paths "${SLURM_TEST_PATHS:-24000}" --targets 20 --seed 1)
LIMIT=${SLURM_TEST_LIMIT:-150} # seconds a submission may take

bin=${1:-$root/target/release/hybrid-robot}
if [[ ! -x "$bin" ]]; then
    (cd "$root" && cargo build --release --quiet)
fi
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

missing=()
command -v slurmctld >/dev/null 2>&1 || missing+=(slurm-wlm)
command -v munged >/dev/null 2>&1 || missing+=(munge)
command -v jq >/dev/null 2>&1 || missing+=(jq)
if ((${#missing[@]} > 0)); then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi

tmp=$(mktemp -d /tmp/hr-slurm.XXXXXX)
conf="$tmp/slurm.conf"
export SLURM_CONF="$conf"
say() { echo "slurm-test: $*"; }

# stop PIDFILE NAME: the daemon whose pid is in PIDFILE, TERM then KILL.
stop() {
    [[ -s "$1" ]] || return 0
    local pid
    pid=$(cat "$1")
    kill "$pid" 2>/dev/null || return 0
    for _ in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 0.1
    done
    kill -KILL "$pid" 2>/dev/null || true
}
cleanup() {
    local status=$?
    trap - EXIT
    if ((status != 0)); then
        say "FAILED (exit $status); the last lines of the daemons' logs:" >&2
        tail -n 5 "$tmp"/slurmctld.log "$tmp"/slurmd.log "$tmp"/munged.log 2>/dev/null >&2 || true
    fi
    if [[ -s "$tmp/slurmctld.pid" ]]; then
        scancel --quiet --user="$(id -un)" 2>/dev/null || true
    fi
    stop "$tmp/slurmd.pid"
    stop "$tmp/slurmctld.pid"
    stop "$tmp/munged.pid"
    rm -rf "$tmp"
    exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# munged, with its own key, socket and pid file.
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool"
chmod 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --force --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/socket" \
    --pid-file="$tmp/munged.pid" --log-file="$tmp/munged.log" --seed-file="$tmp/munge/seed"
for _ in $(seq 50); do [[ -s "$tmp/munged.pid" ]] && break; sleep 0.1; done

host=$(hostname -s)
cat >"$conf" <<CONF
ClusterName=hrtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
DependencyParameters=kill_invalid_depend
SchedulerParameters=sched_interval=1
MinJobAge=600
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -f "$conf"
slurmd -f "$conf"
up=
for _ in $(seq 100); do
    if [[ "$(sinfo -h -o %t 2>/dev/null)" == idle* ]]; then up=1; break; fi
    sleep 0.2
done
[[ -n "$up" ]] || { say "the node did not come up idle: $(sinfo 2>&1 | tail -1)" >&2; exit 1; }
say "slurm $(sinfo -V | awk '{print $2}'): node $host idle with $(sinfo -h -o %c) CPUs"

# wait_gone JOBID...: until no job of those ids is pending or running.
wait_gone() {
    local deadline=$((SECONDS + LIMIT)) ids
    ids=$(IFS=,; echo "$*")
    while [[ -n "$(squeue -h -j "$ids" -o %i 2>/dev/null)" ]]; do
        if ((SECONDS > deadline)); then
            say "jobs $ids still queued after ${LIMIT} s:" >&2
            squeue >&2
            exit 1
        fi
        sleep 0.2
    done
}
# state JOBID: a job's state (scontrol keeps ended jobs for MinJobAge).
state() { scontrol -o show job "$1" | grep -oE 'JobState=[A-Z_]+' | cut -d= -f2 | sort -u | paste -sd, -; }
# same A B: the reports are equal but for their wall-time fields.
strip='walk(if type == "object" then del(.wall_time_s, .paths_per_second, .wall_time_ms) else . end)'
same() { cmp -s <(jq -S "$strip" "$1") <(jq -S "$strip" "$2"); }
# submit ARGS: submit.sh's array and merge job ids.
submit() {
    local line
    line=$("$here/submit.sh" "$@")
    echo "$line" >&2
    sed -E 's/^submitted: array ([0-9]+) .*merge ([0-9]+) .*/\1 \2/' <<<"$line"
}
now() { date +%s.%N; }

# 1. One process, every core.
t0=$(now)
"$bin" campaign "${CAMPAIGN[@]}" --json >"$tmp/whole.json"
t1=$(now)
paths=$(jq .header.paths_run "$tmp/whole.json")
single=$(jq -n "$t1 - $t0")
say "one process: $paths paths in $(printf %.2f "$single") s"

# 2. The array and its merge.
out="$tmp/run"
submitted=$(now)
read -r array merge < <(submit campaign "$bin" "$out" "$SHARDS" "${CAMPAIGN[@]}")
wait_gone "$array" "$merge"
[[ "$(state "$merge")" == COMPLETED ]] || { say "merge job $merge: $(state "$merge")" >&2; cat "$out"/logs/hr-merge-*.out >&2; exit 1; }
same "$out/merged.json" "$tmp/whole.json" || { say "merged report differs from the unsharded one" >&2; exit 1; }
last=$(cat "$out"/.time-* | awk 'BEGIN { m = 0 } { if ($3 > m) m = $3 } END { printf "%.6f", m }')
array_s=$(jq -n "$last - $submitted")
ratio=$(jq -n "$single / $array_s" | xargs printf %.2f)
# Each task's own rate (its paths over its run, process start included) on
# the one CPU Slurm gave it, and the time Slurm added around the tasks.
per_task=$(for k in $(seq "$SHARDS"); do
    read -r _ a b <"$out/.time-$k"
    echo "$(jq ".header.paths_run / ($b - $a)" "$out/shard-$k.json")"
done | awk '{ s += $1 } END { printf "%.0f", s / NR }')
busy=$(cat "$out"/.time-* | awk '{ s += $3 - $2 } END { printf "%.2f", s }')
say "array of $SHARDS: $paths paths in $(printf %.2f "$array_s") s from submission (tasks busy $busy s in all on 2 CPUs, $per_task paths/s per task on 1 CPU); merged.json equals the unsharded report"

# 3. Task 3 killed, the merge refused, shard 3 re-run, the merge again.
out="$tmp/killed"
read -r array merge < <(HYBRID_ROBOT_SLURM_KILL_TASK=3 submit campaign "$bin" "$out" "$SHARDS" "${CAMPAIGN[@]}")
wait_gone "$array" "$merge"
[[ "$(state "${array}_3")" == FAILED ]] || { say "task 3: $(state "${array}_3"), expected FAILED" >&2; exit 1; }
[[ "$(state "$merge")" == CANCELLED ]] || { say "merge $merge after a failed task: $(state "$merge"), expected CANCELLED" >&2; exit 1; }
[[ ! -e "$out/shard-3.json" && ! -e "$out/merged.json" ]] || { say "a killed shard left a report" >&2; exit 1; }
status=0
sbatch --wait --quiet --output="$out/logs/refused.out" "$here/campaign-merge.sbatch" "$bin" "$out" "$SHARDS" || status=$?
if ((status != 2)) || ! grep -q 'shard 3/8 missing' "$out/logs/refused.out" || [[ -e "$out/merged.json" ]]; then
    say "the merge of 7 shards exited $status: $(cat "$out/logs/refused.out")" >&2
    exit 1
fi
say "task 3 killed: merge job cancelled by Slurm; merge by hand exit 2: $(grep -o 'shard 3/8 missing.*' "$out/logs/refused.out" | cut -c1-60)..."
read -r array merge < <(submit rerun "$bin" "$out" "$SHARDS" 3)
wait_gone "$array" "$merge"
[[ "$(state "$merge")" == COMPLETED ]] || { say "merge after the re-run: $(state "$merge")" >&2; exit 1; }
same "$out/merged.json" "$tmp/whole.json" || { say "merged report after the re-run differs" >&2; exit 1; }

# 4. A sweep: unsharded, then an array of shards and its merge.
(cd "$root" && "$bin" cycle "${SWEEP[@]}" --json) >"$tmp/sweep.json"
out="$tmp/sweep"
read -r array merge < <(cd "$root" && submit sweep "$bin" "$out" "$SWEEP_SHARDS" "$root/${SWEEP[0]}" "${SWEEP[@]:1}")
wait_gone "$array" "$merge"
[[ "$(state "$merge")" == COMPLETED ]] || { say "sweep merge job $merge: $(state "$merge")" >&2; cat "$out"/logs/hr-sweep*.out >&2; exit 1; }
cmp -s "$out/merged.json" "$tmp/sweep.json" || { say "merged sweep differs from the unsharded one" >&2; exit 1; }
sweep_points=$(jq '.points | length' "$tmp/sweep.json")
say "sweep of $sweep_points points as $SWEEP_SHARDS shards: merged.json equals the unsharded report byte for byte (stability lost at slope = $(jq .stability_lost_at "$tmp/sweep.json"))"

echo "slurm: $SHARDS shards of a $paths-path campaign on a local Slurm node of 2 CPUs; merged equals unsharded (but for wall times): yes; killed shard 3/8: merge refused (exit 2), re-run alone, then equal: yes; throughput ratio $ratio ($(jq -n "$paths / $array_s" | xargs printf %.0f) paths/s across the array vs $(jq -n "$paths / $single" | xargs printf %.0f) in one process); sweep of $sweep_points points as $SWEEP_SHARDS shards: merged equals unsharded byte for byte: yes"

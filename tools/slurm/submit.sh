#!/usr/bin/env bash
# Submits a sharded campaign or `cycle --sweep` to Slurm: a job array of
# its N shards and the merge that runs when every shard succeeded.
#
#   tools/slurm/submit.sh campaign BIN OUT N [CAMPAIGN FLAGS...]
#   tools/slurm/submit.sh rerun BIN OUT N K    # shard K again, then the merge
#   tools/slurm/submit.sh sweep BIN OUT N MODEL --edge LABEL --sweep NAME=A:B:STEP --segment M [CYCLE FLAGS...]
#
# BIN: the hybrid-robot binary (a path the nodes see); OUT: the output
# directory (shared by the nodes); N: the shard count. `campaign` runs
#   sbatch --array=1-N --output=OUT/logs/%x-%A_%a.out campaign-shard.sbatch BIN OUT N FLAGS...
#   sbatch --dependency=afterok:ARRAY --output=OUT/logs/%x-%j.out campaign-merge.sbatch BIN OUT N
# and keeps FLAGS in OUT/campaign.flags, which `rerun` reads, so a re-run
# shard is a shard of the same campaign. `sweep` does the same with
# sweep-shard.sbatch and sweep-merge.sbatch, MODEL and its flags kept in
# OUT/sweep.flags (`rerun` re-runs a sweep's shard when OUT holds a sweep). Options for both jobs (partition,
# time limit, --cpus-per-task for the shards) come from sbatch's input
# variables: SBATCH_PARTITION, SBATCH_TIMELIMIT, SBATCH_CPUS_PER_TASK, ...
# Prints `submitted: array ARRAY (...), merge MERGE (...)`; the merged
# report is OUT/merged.json.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

usage() {
    sed -n '5,7p' "$0" | sed 's/^#   /usage: /' >&2
    exit 2
}
(($# >= 4)) || usage
what=$1 bin=$2 out=$3 n=$4
shift 4
[[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "submit: N must be a positive integer, not \`$n\`" >&2; exit 2; }
[[ -x "$bin" ]] || { echo "submit: $bin is not an executable" >&2; exit 2; }
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

case "$what" in
campaign | sweep)
    (($# >= 1)) || [[ "$what" == campaign ]] || usage
    printf '%s\n' "$@" >"$out/$what.flags.tmp"
    mv "$out/$what.flags.tmp" "$out/$what.flags"
    kind=$what
    tasks="1-$n"
    flags=("$@")
    ;;
rerun)
    (($# == 1)) || usage
    k=$1
    [[ "$k" =~ ^[0-9]+$ ]] && ((k >= 1 && k <= n)) || { echo "submit: K must be in 1..$n, not \`$k\`" >&2; exit 2; }
    if [[ -f "$out/sweep.flags" ]]; then
        kind=sweep
    elif [[ -f "$out/campaign.flags" ]]; then
        kind=campaign
    else
        echo "submit: $out/campaign.flags: no campaign or sweep was submitted to $out" >&2
        exit 2
    fi
    mapfile -t flags <"$out/$kind.flags"
    tasks="$k"
    ;;
*) usage ;;
esac

array=$(sbatch --parsable --array="$tasks" --output="$out/logs/%x-%A_%a.out" \
    "$here/$kind-shard.sbatch" "$bin" "$out" "$n" "${flags[@]}")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --output="$out/logs/%x-%j.out" \
    "$here/$kind-merge.sbatch" "$bin" "$out" "$n")
merge=${merge%%;*}
echo "submitted: array $array (tasks $tasks of $n), merge $merge (after every task succeeded; writes $out/merged.json)"

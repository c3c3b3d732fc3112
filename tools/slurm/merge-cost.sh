#!/usr/bin/env bash
# The cost of `campaign merge` as the shard count grows: time and peak
# memory (/usr/bin/time -v) of the binary merging the 8, 64 and 512 shard
# reports of one small campaign, each merged report checked against the
# unsharded one (but for wall times).
#
#   tools/slurm/merge-cost.sh [BIN]   # BIN: default target/release/hybrid-robot
#
# Prints one line per shard count: the files' total size, the merge's wall
# time and its maximum resident set size; then the unsharded run's.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$root/target/release/hybrid-robot}
CAMPAIGN=(--paths 2048 --targets 20 --seed 1 --jobs 1)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
strip='walk(if type == "object" then del(.wall_time_s, .paths_per_second, .wall_time_ms) else . end)'

# measure FILE CMD...: runs CMD under /usr/bin/time -v; prints "WALL_S RSS_KIB".
measure() {
    local log=$1
    shift
    /usr/bin/time -v "$@" 2>"$log.time" >"$log"
    awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, t, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + t[i] }
                /Maximum resident set size/ { rss = $2 }
                END { printf "%.3f %d\n", s, rss }' "$log.time"
}

read -r whole_s whole_kib < <(measure "$tmp/whole.json" "$bin" campaign "${CAMPAIGN[@]}" --json)
for count in 8 64 512; do
    mkdir -p "$tmp/$count"
    for k in $(seq "$count"); do
        "$bin" campaign "${CAMPAIGN[@]}" --shard "$k/$count" --json >"$tmp/$count/shard-$k.json"
    done
    kib=$(du -sk "$tmp/$count" | cut -f1)
    read -r s rss < <(measure "$tmp/merged-$count.json" "$bin" campaign merge --json "$tmp/$count"/shard-*.json)
    if ! cmp -s <(jq -S "$strip" "$tmp/merged-$count.json") <(jq -S "$strip" "$tmp/whole.json"); then
        echo "merge-cost: the merge of $count shards differs from the unsharded report" >&2
        exit 1
    fi
    echo "merge-cost: $count shards ($kib KiB of JSON): merge ${s} s wall, max RSS $rss KiB; equal to the unsharded report"
done
echo "merge-cost: unsharded campaign (${CAMPAIGN[*]}): ${whole_s} s wall, max RSS $whole_kib KiB"

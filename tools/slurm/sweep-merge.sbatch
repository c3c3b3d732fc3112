#!/usr/bin/env bash
# The merge of a sweep's shards, as a job that runs once they all
# succeeded.
#
#   sbatch --dependency=afterok:JOBID [--output=OUT/logs/%x-%j.out] \
#       tools/slurm/sweep-merge.sbatch BIN OUT N
#
#   BIN   the hybrid-robot binary; OUT the directory the array
#         (sweep-shard.sbatch) wrote to; N its shard count.
#   --dependency=afterok:JOBID (sbatch): JOBID is the array's job id.
#
# Writes OUT/merged.json, the report the unsharded
# `cycle MODEL --sweep ... --segment M --json` prints (byte for byte),
# atomically: `cycle merge` refuses (exit 2, naming the shard) a missing,
# duplicated or corrupt shard or a shard of another sweep, and then nothing
# is written.
#SBATCH --job-name=hr-sweep-merge
#SBATCH --ntasks=1
set -euo pipefail

if (($# != 3)); then
    echo "usage: sbatch sweep-merge.sbatch BIN OUT N" >&2
    exit 2
fi
bin=$1 out=$2 n=$3
shopt -s nullglob
files=("$out"/shard-*.json)
if ((${#files[@]} == 0)); then
    echo "sweep-merge: no shard report in $out (expected shard-1.json ... shard-$n.json)" >&2
    exit 2
fi
tmp="$out/.merged.json.${SLURM_JOB_ID:-$$}"
trap 'rm -f "$tmp"' EXIT
"$bin" cycle merge "${files[@]}" >"$tmp"
mv "$tmp" "$out/merged.json"
echo "sweep-merge: ${#files[@]} shards of $n merged into $out/merged.json"

#!/usr/bin/env bash
# The merge of a campaign's shards, as a job that runs once they all
# succeeded.
#
#   sbatch --dependency=afterok:JOBID [--output=OUT/logs/%x-%j.out] \
#       tools/slurm/campaign-merge.sbatch BIN OUT N
#
# Parameters and how they map to Slurm:
#   BIN   the hybrid-robot binary, at a path the node can read.
#   OUT   the directory the array (campaign-shard.sbatch) wrote to.
#   N     its shard count (its --array=1-N).
#   --dependency=afterok:JOBID (sbatch): JOBID is the array's job id, so
#         the merge starts only when every task exited 0; when one failed
#         the dependency can never be met (with
#         DependencyParameters=kill_invalid_depend, Slurm cancels the merge).
#
# Writes OUT/merged.json, the report an unsharded `campaign --json` gives
# (equal but for wall times), atomically: `campaign merge` refuses (exit 2,
# naming the shard or its file) a missing, partial, corrupt or duplicated
# shard, and then nothing is written. The merge reads every OUT/shard-*.json,
# so a shard missing is named as `shard K/N missing`.
#SBATCH --job-name=hr-merge
#SBATCH --ntasks=1
set -euo pipefail

if (($# != 3)); then
    echo "usage: sbatch campaign-merge.sbatch BIN OUT N" >&2
    exit 2
fi
bin=$1 out=$2 n=$3
shopt -s nullglob
files=("$out"/shard-*.json)
if ((${#files[@]} == 0)); then
    echo "campaign-merge: no shard report in $out (expected shard-1.json ... shard-$n.json)" >&2
    exit 2
fi
tmp="$out/.merged.json.${SLURM_JOB_ID:-$$}"
trap 'rm -f "$tmp"' EXIT
"$bin" campaign merge --json "${files[@]}" >"$tmp"
mv "$tmp" "$out/merged.json"
echo "campaign-merge: ${#files[@]} shards of $n merged into $out/merged.json"

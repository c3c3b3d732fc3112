#!/usr/bin/env bash
# One shard of a `cycle --sweep` parameter study as one task of a Slurm job
# array.
#
#   sbatch --array=1-N [--output=OUT/logs/%x-%A_%a.out] \
#       tools/slurm/sweep-shard.sbatch BIN OUT N MODEL [CYCLE FLAGS...]
#
# Parameters and how they map to Slurm:
#   BIN   the hybrid-robot binary, at a path every node can read.
#   OUT   the output directory, shared by every node (created if missing).
#   N     the shard count; the array must be exactly 1-N (sbatch --array=1-N):
#         task SLURM_ARRAY_TASK_ID = K runs `cycle MODEL --shard K/N --json`.
#   MODEL the model file (a path every node can read).
#   CYCLE FLAGS  passed to `cycle` as they are, the same for every task:
#         --edge, --sweep NAME=FROM:TO:STEP, --segment M (needed when N > 1;
#         N at most the number of segments), --set, --init.
# A sweep task is one thread: leave --cpus-per-task at 1. Other sbatch
# options come from the command line or sbatch's input variables.
#
# Writes OUT/shard-K.json (the shard report `cycle merge` reads)
# atomically: a temporary file renamed only when the shard exits 0, so a
# failed or killed task leaves none and the merge names shard K/N missing.
#SBATCH --job-name=hr-sweep
#SBATCH --ntasks=1
set -euo pipefail

if (($# < 4)); then
    echo "usage: sbatch --array=1-N sweep-shard.sbatch BIN OUT N MODEL [CYCLE FLAGS...]" >&2
    exit 2
fi
bin=$1 out=$2 n=$3 model=$4
shift 4
k=${SLURM_ARRAY_TASK_ID:?not a job array task: submit with sbatch --array=1-N}
if ! [[ "$n" =~ ^[1-9][0-9]*$ ]] || ((k < 1 || k > n)); then
    echo "sweep-shard: task $k is not a shard of N=$n: submit with --array=1-$n" >&2
    exit 2
fi
mkdir -p "$out"
tmp="$out/.shard-$k.json.${SLURM_JOB_ID:-$$}"
trap 'rm -f "$tmp"' EXIT
status=0
"$bin" cycle "$model" --shard "$k/$n" --json "$@" >"$tmp" || status=$?
if ((status != 0)); then
    echo "sweep-shard: shard $k/$n exited $status; OUT/shard-$k.json not written" >&2
    exit "$status"
fi
mv "$tmp" "$out/shard-$k.json"

#!/usr/bin/env bash
# One shard of a campaign as one task of a Slurm job array.
#
#   sbatch --array=1-N [--cpus-per-task=C] [--output=OUT/logs/%x-%A_%a.out] \
#       tools/slurm/campaign-shard.sbatch BIN OUT N [CAMPAIGN FLAGS...]
#
# Parameters and how they map to Slurm:
#   BIN   the hybrid-robot binary, at a path every node can read.
#   OUT   the output directory, shared by every node (created if missing).
#   N     the shard count; the array must be exactly 1-N (sbatch --array=1-N):
#         task SLURM_ARRAY_TASK_ID = K runs `campaign --shard K/N`.
#   CAMPAIGN FLAGS  passed to `campaign` as they are (--paths, --seed,
#         --targets, --compare, --kinds); the same for every task.
#   --cpus-per-task=C (sbatch) becomes the campaign's --jobs C
#         (SLURM_CPUS_PER_TASK; 1 when unset).
# Other sbatch options (partition, time limit, account) come from the
# command line or sbatch's own input variables (SBATCH_PARTITION,
# SBATCH_TIMELIMIT, ...).
#
# Writes OUT/shard-K.json (the shard's JSON report, what `campaign merge`
# reads) atomically: the report goes to a temporary file that is renamed
# only when the shard exits 0, so a task that is killed or fails leaves no
# shard-K.json, the merge names shard K/N missing, and
# `sbatch --array=K ...` with the same parameters repeats just that shard.
#
# A failure drill: with HYBRID_ROBOT_SLURM_KILL_TASK=K in the task's
# environment (sbatch --export=ALL,HYBRID_ROBOT_SLURM_KILL_TASK=K), task K
# kills its campaign process with SIGKILL as soon as it started it, and
# fails as a killed task does.
#SBATCH --job-name=hr-campaign
#SBATCH --ntasks=1
set -euo pipefail

if (($# < 3)); then
    echo "usage: sbatch --array=1-N campaign-shard.sbatch BIN OUT N [CAMPAIGN FLAGS...]" >&2
    exit 2
fi
bin=$1 out=$2 n=$3
shift 3
k=${SLURM_ARRAY_TASK_ID:?not a job array task: submit with sbatch --array=1-N}
if ! [[ "$n" =~ ^[1-9][0-9]*$ ]] || ((k < 1 || k > n)); then
    echo "campaign-shard: task $k is not a shard of N=$n: submit with --array=1-$n" >&2
    exit 2
fi
mkdir -p "$out"
tmp="$out/.shard-$k.json.${SLURM_JOB_ID:-$$}"
trap 'rm -f "$tmp"' EXIT
start=$(date +%s.%N)
"$bin" campaign --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" --json "$@" >"$tmp" &
pid=$!
if [[ "${HYBRID_ROBOT_SLURM_KILL_TASK:-}" == "$k" ]]; then
    kill -KILL "$pid"
fi
status=0
wait "$pid" || status=$?
if ((status != 0)); then
    echo "campaign-shard: shard $k/$n exited $status; OUT/shard-$k.json not written" >&2
    exit "$status"
fi
mv "$tmp" "$out/shard-$k.json"
# When the shard ran (seconds since the epoch): what the throughput of an
# array is measured from.
echo "$k $start $(date +%s.%N)" >"$out/.time-$k"

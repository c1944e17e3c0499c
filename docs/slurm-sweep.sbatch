#!/usr/bin/env bash
# A cotransport sweep as a Slurm job array: one shard per array task, then one merge.
#
#   sbatch --array=1-8 docs/slurm-sweep.sbatch paper-hexarotor-losses        # the shards
#   sbatch --dependency=afterok:<array job id> --wrap \
#     "cotransport sweep merge runs/sweep-paper-hexarotor-losses/shard-*-of-8 \
#        --out runs/sweep-paper-hexarotor-losses/all"                        # the merge
#
# Shards are 1-based like SLURM_ARRAY_TASK_ID with --array=1-N: shard K of N holds the runs
# whose index i has i mod N = K - 1, so the N shards are disjoint, cover every run, and each
# shard's rows are the same whichever node or core count runs it. A task that is requeued or
# preempted resumes from its folder's journal.jsonl (rows already there are not run again).
# The merge refuses folders of different sweeps (sweep.json's hash), a run in two folders and
# runs in none, and writes the same table, byte for byte, as one machine running the whole sweep.
#
#SBATCH --job-name=cotransport-sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

SWEEP="${1:?usage: sbatch --array=1-N slurm-sweep.sbatch SWEEP (a built-in name or a .toml file)}"
K="${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=1-N}"
N="${SLURM_ARRAY_TASK_COUNT:?run as a job array: sbatch --array=1-N}"
NAME="$(basename "${SWEEP}" .toml)"
OUT="runs/sweep-${NAME}/shard-${K}-of-${N}"

# One worker per allocated core; no progress bar in batch logs.
cotransport sweep "${SWEEP}" --shard "${K}/${N}" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "${OUT}" --quiet

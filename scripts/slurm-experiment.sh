#!/bin/bash
# One experiment over a Slurm job array: array task K of N drives the K-th shard of the
# evaluation runs into OUT/shard-K; a requeued or restarted task resumes from its checkpoints.
#
#   jid=$(sbatch --parsable --array=1-8 scripts/slurm-experiment.sh experiments/exp2.toml out/exp2)
#   sbatch --dependency=afterok:$jid --wrap "appeal experiment merge out/exp2/shard-* -o out/exp2/report"
#
# The merged report is byte for byte the one `appeal experiment FILE -o OUT` writes on one machine.
#SBATCH --job-name=appeal-experiment
#SBATCH --cpus-per-task=4
#SBATCH --requeue
set -euo pipefail
file=${1:?usage: sbatch --array=1-N scripts/slurm-experiment.sh EXPERIMENT.toml OUT}
out=${2:?usage: sbatch --array=1-N scripts/slurm-experiment.sh EXPERIMENT.toml OUT}
k=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-N)}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array=1-N)}
dir="$out/shard-$k"
resume=()
if [ -f "$dir/.checkpoints/manifest.json" ]; then
  resume=(--resume)
fi
exec appeal experiment "$file" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" "${resume[@]}" -o "$dir"

#!/bin/sh
# One task of a Slurm job array that runs a sweep's emitted job list.
#
#   sbatch --array=0-(M-1) configs/slurm/sweep-array.sbatch JOBS.txt
#
# Task k of M runs the lines k, k+M, k+2M, ... (counting from 0) of
# JOBS.txt, so a list longer than the site's MaxArraySize still fits in
# one array. Each line is one `rcsim sweep ... --only HASH --db SHARD`
# command from `rcsim sweep CONFIG --emit-jobs`; it writes its own shard
# and skips its run if the shard already has it, so a resubmitted array
# only runs what is missing. configs/slurm/submit.sh does the submitting.
#SBATCH --job-name=rcsim-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1

jobs_file=${1:?usage: sweep-array.sbatch JOBS.txt}
count=${SLURM_ARRAY_TASK_COUNT:?not inside a Slurm job array}
task=${SLURM_ARRAY_TASK_ID:?not inside a Slurm job array}

# A failed line fails the task (Slurm records it) but the task's other
# lines still run.
awk -v n="$count" -v k="$task" \
    '(NR - 1) % n == k { if (system($0) != 0) bad = 1 } END { exit bad }' "$jobs_file"

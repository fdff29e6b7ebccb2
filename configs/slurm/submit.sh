#!/bin/sh
# Submits a sweep to Slurm: a job array over the runs not yet in DB, then
# a merge job that starts once every array task has ended (afterany: the
# runs that finished are merged even if some failed; submitting again
# runs only those still missing).
#
#   configs/slurm/submit.sh CONFIG DB [--set KEY=VALUE]...
#
# Environment: RCSIM (default build/rcsim), SHARDS (default
# results/shards/CONFIG-NAME), MAX_TASKS (default 1000, below Slurm's
# default MaxArraySize of 1001), SBATCH_ARGS (extra sbatch options, such
# as a partition or an account). Run it from the repository root; the
# jobs run in the same folder, so it must be on a file system the compute
# nodes share.
set -eu
[ $# -ge 2 ] || { echo "usage: $0 CONFIG DB [--set KEY=VALUE]..." >&2; exit 2; }
rcsim=${RCSIM:-build/rcsim}
config=$1
db=$2
shift 2
shards=${SHARDS:-results/shards/$(basename "$config" .ini)}
here=$(dirname "$0")

mkdir -p "$shards"
"$rcsim" sweep "$config" "$@" --db "$db" --emit-jobs --shard-dir "$shards" > "$shards/jobs.txt"
runs=$(wc -l < "$shards/jobs.txt")
if [ "$runs" -eq 0 ]; then
    echo "submit: every run of $config is already in $db"
    exit 0
fi
tasks=${MAX_TASKS:-1000}
[ "$runs" -lt "$tasks" ] && tasks=$runs

# shellcheck disable=SC2086 # SBATCH_ARGS is a list of options
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((tasks - 1)) \
    --output="$shards/slurm-%A_%a.out" "$here/sweep-array.sbatch" "$shards/jobs.txt")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name=rcsim-merge \
    --dependency=afterany:"$array" --output="$shards/merge-%j.out" \
    --wrap "\"$rcsim\" merge \"$db\" \"$shards\"/*.db")
merge=${merge%%;*}
echo "submit: $runs runs in array job $array ($tasks tasks); merge job $merge into $db"

#!/usr/bin/env bash
# A Monte Carlo as a Slurm job array (docs/monte-carlo.md, "Shards and merge"): task K of the
# array runs shard K/N of the experiment into OUT/shard-K, and one merge job, which Slurm
# starts once every task has succeeded, writes the whole run's montecarlo.csv, montecarlo.md
# and figures into OUT/merged, byte for byte those of `stewart experiment --config CONFIG`.
#
# On the login node, with `stewart` on the compute nodes' PATH (`cargo install --path .`) and
# CONFIG, its .fis files and OUT on a file system every node sees:
#
#   examples/cluster/slurm-array.sh CONFIG OUT N
#
# submits the array (this script as `shard`, N tasks) and the merge (as `merge`). The two
# steps also run by hand, as tests/shards.rs runs them:
#
#   SLURM_ARRAY_TASK_ID=K examples/cluster/slurm-array.sh shard CONFIG OUT N   # K = 1..N
#   examples/cluster/slurm-array.sh merge CONFIG OUT N
#
# CPUS_PER_TASK (default 4) and TIME_LIMIT (default 02:00:00) set each task's share.
set -euo pipefail

usage="usage: slurm-array.sh [shard|merge] CONFIG OUT N"
mode=submit
case "${1:-}" in
shard | merge) mode=$1 && shift ;;
esac
config=${1:?$usage}
out=${2:?$usage}
n=${3:?$usage}

case $mode in
submit)
    mkdir -p "$out/logs"
    array=$(sbatch --parsable --job-name=stewart-shards --array="1-$n" \
        --cpus-per-task="${CPUS_PER_TASK:-4}" --time="${TIME_LIMIT:-02:00:00}" \
        --output="$out/logs/shard-%a.log" "$0" shard "$config" "$out" "$n")
    array=${array%%;*}
    sbatch --parsable --job-name=stewart-merge --dependency="afterok:$array" \
        --cpus-per-task=2 --time=00:30:00 \
        --output="$out/logs/merge.log" "$0" merge "$config" "$out" "$n"
    ;;
shard)
    # The draws run on the task's CPUs.
    if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK; fi
    k=$((SLURM_ARRAY_TASK_ID))
    stewart experiment --config "$config" --out "$out/shard-$k" --shard "$k/$n"
    ;;
merge)
    shards=()
    for k in $(seq 1 "$n"); do shards+=("$out/shard-$k"); done
    stewart merge "${shards[@]}" --out "$out/merged"
    ;;
esac

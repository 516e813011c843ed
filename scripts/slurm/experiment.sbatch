#!/usr/bin/env bash
# A Slurm job array of `selfother experiment`: array task K of N runs shard K/N of the suite
# (`--shard K/N`) and writes "$OUT/shard-K.json"; `selfother experiment merge` then joins the
# N files into the whole run's table and JSON.
#
#   jid=$(sbatch --parsable --array=1-8 scripts/slurm/experiment.sbatch --suite paper --split test)
#   sbatch --dependency=afterok:$jid --wrap \
#       'selfother experiment merge out/experiment/shard-*.json --json out/experiment/paper.json'
#
# (or the merge by hand once `squeue -j $jid` is empty; the merged table is in the merge job's
# slurm-JOBID.out). Run it from the directory the outputs should go to: Slurm starts each task
# there (SLURM_SUBMIT_DIR).
#
# Arguments: passed on to `selfother experiment` (--suite, --split, --trials, --sweep,
# --config, --rules, --max-duration, …), the same for every task; --shard, --json and --jobs
# are the script's. The array must be 1-N.
#
# Environment (each with its default):
#   SELFOTHER  the binary: `selfother` on PATH, else target/release/selfother
#   OUT        the directory of the shards' JSON, created if missing: out/experiment
#   SHARDS     N: SLURM_ARRAY_TASK_COUNT (set it to re-run some shards of an N-shard run,
#              e.g. `SHARDS=8 sbatch --array=3,5 ...`)
#   JOBS       trials at once in a task: SLURM_CPUS_PER_TASK, else 1
#
# The #SBATCH lines below are defaults; sbatch's own options override them.
#SBATCH --job-name=selfother-experiment
#SBATCH --array=1-4
#SBATCH --cpus-per-task=2
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

die() {
    echo "experiment.sbatch: $*" >&2
    exit 2
}

[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "not a task of a job array (submit it with sbatch --array=1-N)"
K=$SLURM_ARRAY_TASK_ID
N=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}
[ -n "$N" ] || die "SHARDS or SLURM_ARRAY_TASK_COUNT must say how many shards there are"
[ "$K" -ge 1 ] && [ "$K" -le "$N" ] || die "task $K of an array of $N: the array must be 1-$N (or set SHARDS)"
for arg in "$@"; do
    case $arg in
    --shard | --shard=* | --json | --json=* | --jobs | --jobs=*)
        die "$arg is the script's (task K writes \$OUT/shard-K.json; JOBS sets --jobs)"
        ;;
    esac
done
SELFOTHER=${SELFOTHER:-$(command -v selfother || echo target/release/selfother)}
[ -x "$SELFOTHER" ] || die "no selfother binary at $SELFOTHER (set SELFOTHER)"
OUT=${OUT:-out/experiment}
JOBS=${JOBS:-${SLURM_CPUS_PER_TASK:-1}}
mkdir -p "$OUT"
echo "experiment.sbatch: shard $K/$N on $(hostname), $JOBS at a time, to $OUT/shard-$K.json" >&2
exec "$SELFOTHER" experiment "$@" --shard "$K/$N" --jobs "$JOBS" --json "$OUT/shard-$K.json"

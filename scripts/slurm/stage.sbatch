#!/usr/bin/env bash
# One stage of the pipeline as a Slurm job: `pipeline sim`, or one array task's share of
# `pipeline mesh` or `pipeline render`.
#
#   sbatch [--array=0-7] scripts/slurm/stage.sbatch STAGE [PIPELINE OPTIONS...]
#
# STAGE is sim, mesh or render; the options (--scene, --config, --out, ...) go to pipeline
# as they are. In a job array, task ID of COUNT tasks does part ID - MIN of COUNT of the
# written frames (`pipeline STAGE --shard ...`, see `pipeline mesh --help`): frames
# i N / COUNT .. (i + 1) N / COUNT of N, so that the tasks together do every frame once,
# whatever N is. The array's indices must be contiguous (--array=0-7, not 0-7:2).
#
# The pipeline program is $PIPELINE if set, else `pipeline` on the PATH, else
# target/release/pipeline under the folder the job was submitted from.
#SBATCH --job-name=pipeline
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
set -euo pipefail

stage=${1:?usage: stage.sbatch sim|mesh|render [PIPELINE OPTIONS...]}
shift
case "$stage" in
  sim | mesh | render) ;;
  *) echo "stage.sbatch: unknown stage \`$stage\`: sim, mesh or render" >&2; exit 2 ;;
esac

pipeline=${PIPELINE:-}
if [ -z "$pipeline" ]; then
  if command -v pipeline >/dev/null 2>&1; then
    pipeline=pipeline
  elif [ -x "${SLURM_SUBMIT_DIR:-.}/target/release/pipeline" ]; then
    pipeline=${SLURM_SUBMIT_DIR:-.}/target/release/pipeline
  else
    echo "stage.sbatch: no pipeline program: set PIPELINE=/path/to/pipeline, put it on the PATH, or build it with \`cargo build --release\` in the folder you submit from" >&2
    exit 2
  fi
fi

# The stages use every CPU the job was given.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-${RAYON_NUM_THREADS:-}}
[ -n "$RAYON_NUM_THREADS" ] || unset RAYON_NUM_THREADS

shard=()
if [ "$stage" != sim ] && [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  count=${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT is not set: this Slurm is too old for job arrays here}
  index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
  shard=(--shard "$index/$count")
fi

echo "stage.sbatch: $pipeline $stage ${shard[*]} $* (job ${SLURM_JOB_ID:-none}, task ${SLURM_ARRAY_TASK_ID:-none} on $(hostname))"
exec "$pipeline" "$stage" "${shard[@]}" --quiet "$@"

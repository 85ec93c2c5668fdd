#!/usr/bin/env bash
# Submits the pipeline to Slurm as three jobs that run one after another:
#
#   sim (one job) -> mesh (a job array) -> render (a job array)
#
# each started only when the one before it has ended well (--dependency=afterok). The mesh
# and render arrays split the written frames between their tasks (see stage.sbatch).
#
#   scripts/slurm/submit.sh [--tasks N] [--mesh-tasks N] [--render-tasks N] [--from STAGE]
#                           [--sbatch "OPTIONS"] [PIPELINE OPTIONS...]
#
#   --tasks N          array tasks of mesh and of render (default 8)
#   --mesh-tasks N     array tasks of mesh (default: --tasks)
#   --render-tasks N   array tasks of render (default: --tasks)
#   --from STAGE       start at mesh or render, on frames already written (default sim)
#   --sbatch "OPTS"    more sbatch options for every job (partition, account, time, ...)
#   PIPELINE OPTIONS   --scene, --config, --out and the like, given to every stage
#
# Prints the job ids, one line per stage ("sim 1234"). Job logs go to OUT/slurm-logs/
# (OUT from --out, default out). The environment is passed on (sbatch's default), so
# PIPELINE=/path/to/pipeline picks the program (see stage.sbatch).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
tasks=8 mesh_tasks="" render_tasks="" from=sim extra="" out=out
args=()
die() { printf 'submit.sh: %s\n' "$*" >&2; exit 2; }
count() { [[ "$2" =~ ^[1-9][0-9]*$ ]] || die "$1 takes a number of tasks >= 1, not \`$2\`"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --tasks) count "$1" "${2:-}"; tasks=$2; shift 2 ;;
    --mesh-tasks) count "$1" "${2:-}"; mesh_tasks=$2; shift 2 ;;
    --render-tasks) count "$1" "${2:-}"; render_tasks=$2; shift 2 ;;
    --from)
      case "${2:-}" in sim | mesh | render) from=$2 ;; *) die "--from takes sim, mesh or render, not \`${2:-}\`" ;; esac
      shift 2 ;;
    --sbatch) extra=${2:-}; shift 2 ;;
    --out) out=${2:?--out takes a folder}; args+=("$1" "$2"); shift 2 ;;
    --out=*) out=${1#--out=}; args+=("$1"); shift ;;
    *) args+=("$1"); shift ;;
  esac
done
mesh_tasks=${mesh_tasks:-$tasks}
render_tasks=${render_tasks:-$tasks}
command -v sbatch >/dev/null 2>&1 || die "sbatch is not on the PATH: run this on a Slurm login node"

logs="$out/slurm-logs"
mkdir -p "$logs"
# shellcheck disable=SC2086 # $extra is a list of sbatch options
submit() { sbatch --parsable $extra "$@" | cut -d';' -f1; }

after=()
if [ "$from" = sim ]; then
  sim=$(submit --job-name=pipeline-sim --output="$logs/%x-%j.out" "$here/stage.sbatch" sim "${args[@]}")
  echo "sim $sim"
  after=(--dependency="afterok:$sim")
fi
if [ "$from" != render ]; then
  mesh=$(submit --job-name=pipeline-mesh --array="0-$((mesh_tasks - 1))" --output="$logs/%x-%A_%a.out" "${after[@]}" "$here/stage.sbatch" mesh "${args[@]}")
  echo "mesh $mesh"
  after=(--dependency="afterok:$mesh")
fi
render=$(submit --job-name=pipeline-render --array="0-$((render_tasks - 1))" --output="$logs/%x-%A_%a.out" "${after[@]}" "$here/stage.sbatch" render "${args[@]}")
echo "render $render"

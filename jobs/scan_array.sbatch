#!/usr/bin/env bash
# One task of a kickgas parameter scan: row SLURM_ARRAY_TASK_ID of a scan table.
# Submit with jobs/submit_scan.sh (it sets the array range, the log names, the binary and the
# merge job); docs/jobs.md explains everything here.
#
#   sbatch --array=0-(rows-1) jobs/scan_array.sbatch TABLE OUTDIR [CONFIG.ini]
#
# Table rows (blank lines and # comments skipped; row 0 is the first non-comment line):
#   ALPHAS  PHIS  REPLICAS  FIRST_REPLICA  SEED  [more kickgas run options ...]
# e.g.  0.1,0.2   0.2   8   0   101   --kicks-per-collision 100
#
# Output: OUTDIR/task_<array job id>_<task id>.h5 (the %A_%a of Slurm). Requeue-safe: when Slurm
# requeues the task (node failure, preemption, or this script after the time-limit signal) it
# restarts with SLURM_RESTART_COUNT > 0 and continues from the checkpoint with --resume; a task
# whose result file already exists does nothing.
#
# Time limit: --signal=B:USR1@120 makes Slurm signal this shell 120 s before the limit. The
# shell forwards SIGUSR1 to kickgas (which writes its checkpoint), waits KICKGAS_CHECKPOINT_GRACE
# seconds (default 60) for it, and requeues the task, which then resumes.
#
# Environment: KICKGAS_BIN (the kickgas binary, default kickgas on PATH), KICKGAS_LAUNCH (how to
# start it with SLURM_NTASKS > 1; default "mpirun -np $SLURM_NTASKS"), KICKGAS_CHECKPOINT_INTERVAL
# (seconds, default 1800), KICKGAS_CHECKPOINT_GRACE, KICKGAS_RUN_ARGS (extra options for every row).
#SBATCH --job-name=kickgas-scan
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --signal=B:USR1@120
set -uo pipefail

table=${1:?usage: scan_array.sbatch TABLE OUTDIR [CONFIG.ini]}
outdir=${2:?usage: scan_array.sbatch TABLE OUTDIR [CONFIG.ini]}
config=${3:-}
task=${SLURM_ARRAY_TASK_ID:?not an array task (submit with --array, see jobs/submit_scan.sh)}
array=${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-local}}
bin=${KICKGAS_BIN:-kickgas}
grace=${KICKGAS_CHECKPOINT_GRACE:-60}
restarts=${SLURM_RESTART_COUNT:-0}

row=$(awk -v n="$task" '!/^[[:space:]]*(#|$)/ { if (i++ == n) { print; exit } }' "$table")
if [ -z "$row" ]; then
  echo "scan_array: $table has no row $task" >&2
  exit 2
fi
read -r alphas phis replicas first seed extra <<<"$row"
read -ra extra_args <<<"${extra:-} ${KICKGAS_RUN_ARGS:-}"
mkdir -p "$outdir"
out="$outdir/task_${array}_${task}.h5"
echo "scan_array: $(date '+%F %T') job ${SLURM_JOB_ID:-?} task ${array}_${task} restart $restarts on $(hostname)"
echo "scan_array: row $task: alpha=$alphas phi=$phis replicas=$replicas first=$first seed=$seed ${extra_args[*]}"
if [ -e "$out" ]; then
  echo "scan_array: $out exists: task already done"
  exit 0
fi

cmd=("$bin" run --alpha "$alphas" --phi "$phis" --replicas "$replicas" --first-replica "$first"
     --seed "$seed" --output "$out" --checkpoint-interval "${KICKGAS_CHECKPOINT_INTERVAL:-1800}"
     --progress-interval 60)
[ -n "$config" ] && cmd+=(--config "$config")
cmd+=("${extra_args[@]}")
if [ "$restarts" -gt 0 ] || [ -e "$out.ckpt" ]; then
  cmd+=(--resume)      # kickgas keeps its checkpoints in OUT.ckpt; without them it starts afresh
fi
ntasks=${SLURM_NTASKS:-1}
if [ "$(id -u)" -eq 0 ]; then   # Open MPI refuses root unless told
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
if [ "$ntasks" -gt 1 ]; then
  read -ra launch <<<"${KICKGAS_LAUNCH:-mpirun -np $ntasks}"
  cmd=("${launch[@]}" "${cmd[@]}")
fi
echo "scan_array: ${cmd[*]}"

requeue=0
on_usr1() {
  echo "scan_array: $(date '+%T') SIGUSR1 (time limit near): asking kickgas to checkpoint"
  requeue=1
  kill -USR1 "$pid" 2>/dev/null
}
trap on_usr1 USR1

"${cmd[@]}" &
pid=$!
while :; do
  wait "$pid"
  rc=$?
  if kill -0 "$pid" 2>/dev/null; then     # wait was interrupted by the signal
    if [ "$requeue" = 1 ]; then
      for ((s = 0; s < grace; s++)); do kill -0 "$pid" 2>/dev/null || break; sleep 1; done
      if kill -0 "$pid" 2>/dev/null || [ ! -e "$out" ]; then
        echo "scan_array: $(date '+%T') requeueing ${array}_${task} to resume from the checkpoint"
        scontrol requeue "${array}_${task}"
        sleep 30          # scontrol requeue ends this job; do not fall through meanwhile
        exit 0
      fi
    fi
    continue
  fi
  break
done
trap - USR1
if [ "$requeue" = 1 ] && [ ! -e "$out" ]; then
  echo "scan_array: kickgas stopped (status $rc) after the checkpoint signal: requeueing"
  scontrol requeue "${array}_${task}"
  sleep 30
  exit 0
fi
echo "scan_array: $(date '+%F %T') kickgas exited with status $rc"
exit "$rc"

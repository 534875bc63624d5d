#!/usr/bin/env bash
# Checkpoint and restart: a run stopped by SIGTERM and one killed by SIGKILL, both resumed with
# --resume, give result files bit-identical to an uninterrupted run; no partial result file
# ever appears; the same for the noise-path and bridge engines. Usage: resume_test.sh KICKGAS_BINARY
set -euo pipefail
kickgas=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# With trajectory frames, so that they too go through the checkpoints (compared in /particles).
common=(run --alpha 0.6 --phi 0.2 --N 600 --replicas 3 --equilibration 20 --production 1500
        --batches 8 --quiet --progress-interval 0.05 --trajectory-interval 50)
args=("${common[@]}" --seed 17)

"$kickgas" "${args[@]}" --output "$work/ref.h5" > /dev/null

# Waits until the run in the background ($1 = pid) has written a checkpoint into $2, so that
# the signal really comes in the middle of the run whatever the machine's load.
wait_for_checkpoint() {
  for _ in $(seq 400); do
    if ls "$2"/task_* > /dev/null 2>&1; then sleep 0.3; break; fi
    sleep 0.05
  done
  kill -0 "$1" 2> /dev/null || { echo "FAIL: the run ended before it could be interrupted"; exit 1; }
}

# Runs kickgas with the arguments after $1 and $2 in the background, sends SIGTERM once it has
# written a checkpoint for the output $2, and checks the exit status 5 ($1 names the case).
terminate_after_checkpoint() {
  local what=$1 output=$2 pid status=0
  shift 2
  "$kickgas" "$@" --output "$output" --checkpoint-interval 0.1 > /dev/null &
  pid=$!
  wait_for_checkpoint "$pid" "$output.ckpt"
  kill -TERM "$pid"
  wait "$pid" || status=$?
  [ "$status" -eq 5 ] || { echo "FAIL: ${what}SIGTERM exit status $status, expected 5"; exit 1; }
}

# 1. SIGTERM in the middle: exit status 5, checkpoints left, no result file.
terminate_after_checkpoint "" "$work/term.h5" "${args[@]}"
[ ! -e "$work/term.h5" ] || { echo "FAIL: a result file exists after SIGTERM"; exit 1; }
ls "$work/term.h5.ckpt"/task_* > /dev/null
"$kickgas" "${args[@]}" --output "$work/term.h5" --resume > /dev/null
/usr/bin/python3 "$here/compare_results.py" "$work/ref.h5" "$work/term.h5"
[ ! -e "$work/term.h5.ckpt" ] || { echo "FAIL: checkpoints not removed after success"; exit 1; }

# 2. SIGKILL (no chance to clean up): resume from the last periodic checkpoint.
"$kickgas" "${args[@]}" --output "$work/kill.h5" --checkpoint-interval 0.1 > /dev/null &
pid=$!
wait_for_checkpoint "$pid" "$work/kill.h5.ckpt"
kill -KILL "$pid"
wait "$pid" || true
[ ! -e "$work/kill.h5" ] || { echo "FAIL: a result file exists after SIGKILL"; exit 1; }
"$kickgas" "${args[@]}" --output "$work/kill.h5" --resume > /dev/null
/usr/bin/python3 "$here/compare_results.py" "$work/ref.h5" "$work/kill.h5"

# 3. A checkpoint of another configuration is refused (exit 2).
"$kickgas" "${args[@]}" --output "$work/other.h5" --checkpoint-interval 0.1 > /dev/null &
pid=$!
wait_for_checkpoint "$pid" "$work/other.h5.ckpt"
kill -TERM "$pid"; wait "$pid" || true
status=0
"$kickgas" "${common[@]}" --seed 18 --output "$work/other.h5" --resume > /dev/null 2> "$work/err" || status=$?
[ "$status" -eq 2 ] || { echo "FAIL: resuming another configuration gave status $status"; cat "$work/err"; exit 1; }
grep -q "different configuration" "$work/err"
# 4. The noise-path and bridge engines (--engine noise-path | bridge): SIGTERM in the middle, then
#    --resume, gives the uninterrupted run's file (their snapshots go through the same checkpoint
#    path; the bridge engine's carry its summary stream, window counter and kept halves).
for engine in noise-path bridge; do
  noise=(run --alpha 0.6 --phi 0.2 --N 400 --replicas 2 --equilibration 20 --production 600 --batches 8
         --quiet --progress-interval 0.05 --seed 19 --engine $engine --kicks-per-collision 200)
  "$kickgas" "${noise[@]}" --output "$work/noise_ref.h5" --overwrite > /dev/null
  rm -f "$work/noise.h5"
  terminate_after_checkpoint "$engine " "$work/noise.h5" "${noise[@]}"
  "$kickgas" "${noise[@]}" --output "$work/noise.h5" --resume > /dev/null
  /usr/bin/python3 "$here/compare_results.py" "$work/noise_ref.h5" "$work/noise.h5"
done
echo "resume test: ok"

#!/usr/bin/env bash
# Target precision (--target-stderr, --max-walltime, kickgas plan) and the refusal to overwrite a
# result file. Usage: target_test.sh KICKGAS_BINARY PART, PART one of
#   reach      a target run adds replicas in rounds and stops with every target reached (exit 0)
#   walltime   a tight target with a small --max-walltime: exit 6, the finished replicas written,
#              the others checkpointed; --resume continues from them
#   ranks      1 and 2 ranks give bit-identical result files and the same target report
#   resume     SIGTERM during the second round, then --resume: the uninterrupted result
#   badinput   unknown name, REL <= 0, a malformed item, a negative wall time: exit 2 naming the option
#   overwrite  run --output and merge -o onto an existing file: exit 2 naming it, the file untouched
#   plan       kickgas plan from a pilot predicts the replicas and core-seconds a target run spends
set -euo pipefail
kickgas=$1
part=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
py=/usr/bin/python3
fail() { echo "FAIL: $*"; exit 1; }

# A small driven system: one replica (10 + 100 collisions per particle) takes about 0.07 s; the
# relative standard error of T/T_E is about 1e-2 with 2 replicas of 16 batches, so the target
# 5e-3 needs about 10 replicas: two or three rounds.
common=(run --phi 0.2 --N 200 --equilibration 10 --batches 16 --quiet)
model=("${common[@]}" --alpha 0.8 --production 100)
target=T_over_TE=0.005,Z=0.002

# json FILE EXPR: evaluates a Python expression on the summary JSON `j`.
json() { "$py" -c "import json,sys; j=json.load(open(sys.argv[1])); print($2)" "$1"; }

status_of() { local s=0; "$@" > "$work/out" 2> "$work/err" || s=$?; echo "$s"; }

case "$part" in
reach)
  s=$(status_of "$kickgas" "${model[@]}" --seed 3 --replicas 2 --target-stderr "$target" \
        --output "$work/t.h5" --summary-json "$work/t.json")
  [ "$s" -eq 0 ] || { cat "$work/err"; fail "target run exit status $s, expected 0"; }
  [ "$(json "$work/t.json" "all(p['target_reached'] for p in j['points'])")" = True ] || fail "target not reached"
  [ "$(json "$work/t.json" "all(v['relative_stderr'] <= v['target'] for p in j['points'] for v in p['target_stderr'].values())")" = True ] ||
    fail "a relative standard error above its target"
  rounds=$(json "$work/t.json" "j['run']['rounds']")
  replicas=$(json "$work/t.json" "j['points'][0]['replicas']")
  [ "$rounds" -ge 2 ] && [ "$replicas" -gt 2 ] || fail "no replicas were added ($rounds rounds, $replicas replicas)"
  [ "$(json "$work/t.json" "j['points'][0]['core_seconds'] > 0 and j['points'][0]['collisions_with_equilibration'] == $replicas * 22000")" = True ] ||
    fail "core_seconds or collisions_with_equilibration wrong"
  [ ! -e "$work/t.h5.ckpt" ] || fail "checkpoints left after a complete run"
  # It stops once the targets are reached: started with the final number of replicas, the run
  # adds none (one round) and gives the same result file: the rounds only choose how many.
  "$kickgas" "${model[@]}" --seed 3 --replicas "$replicas" --target-stderr "$target" \
    --output "$work/again.h5" --summary-json "$work/again.json" > /dev/null
  [ "$(json "$work/again.json" "(j['run']['rounds'], j['points'][0]['replicas'])")" = "(1, $replicas)" ] ||
    fail "a run that starts at its target added replicas"
  "$py" "$here/compare_results.py" "$work/t.h5" "$work/again.h5" > /dev/null || fail "the results differ"
  echo "target reached: $rounds rounds, $replicas replicas: $(json "$work/t.json" "{k: round(v['relative_stderr'], 5) for k, v in j['points'][0]['target_stderr'].items()}")"
  ;;
walltime)
  s=$(status_of "$kickgas" "${model[@]}" --seed 3 --replicas 2 --target-stderr T_over_TE=0.00001 \
        --max-walltime 2 --output "$work/w.h5" --summary-json "$work/w.json")
  [ "$s" -eq 6 ] || { cat "$work/err"; fail "exit status $s, expected 6"; }
  [ -e "$work/w.h5" ] || fail "no result file after the wall-time limit"
  grep -q "max-walltime" "$work/err" || fail "no message about --max-walltime"
  [ "$(json "$work/w.json" "j['points'][0]['target_reached']")" = False ] || fail "target_reached true"
  [ "$(json "$work/w.json" "j['run']['machine_dependent'] and j['run']['stopped_by_walltime']")" = True ] ||
    fail "the summary does not say the numbers depend on the machine"
  [ -d "$work/w.h5.ckpt" ] || fail "no checkpoints kept for --resume"
  n=$("$py" -c "import h5py,sys; f=h5py.File(sys.argv[1]); print(len(f['points/point_000/replicas/replica']))" "$work/w.h5")
  [ "$n" -ge 1 ] || fail "no replica written"
  # --resume may replace the result file of a run that left checkpoints; it continues.
  s=$(status_of "$kickgas" "${model[@]}" --seed 3 --replicas 2 --target-stderr T_over_TE=0.00001 \
        --max-walltime 1 --output "$work/w.h5" --summary-json "$work/w2.json" --resume)
  [ "$s" -eq 6 ] || { cat "$work/err"; fail "resumed run: exit status $s, expected 6"; }
  n2=$(json "$work/w2.json" "j['points'][0]['replicas']")
  [ "$n2" -ge "$n" ] || fail "the resumed run has fewer replicas ($n2) than the first ($n)"
  echo "wall-time limit: exit 6, $n replicas written, $n2 after --resume"
  ;;
ranks)
  for np in 1 2; do
    mpiexec -n "$np" --oversubscribe "$kickgas" "${common[@]}" --alpha 0.6,0.8 --production 100 --seed 5 --replicas 2 \
      --target-stderr "$target" --output "$work/r$np.h5" --summary-json "$work/r$np.json" > /dev/null
  done
  "$py" "$here/compare_results.py" "$work/r1.h5" "$work/r2.h5"
  for f in r1 r2; do
    json "$work/$f.json" "[(p['replicas'], p['target_reached'], p['target_stderr']) for p in j['points']], j['run']['rounds']" > "$work/$f.targets"
  done
  cmp "$work/r1.targets" "$work/r2.targets" || fail "the target reports differ between 1 and 2 ranks"
  echo "ranks: identical, $(cat "$work/r1.targets" | cut -c1-80)..."
  ;;
resume)
  args=("${common[@]}" --alpha 0.8 --production 200 --seed 7 --replicas 2 --target-stderr T_over_TE=0.0035)
  "$kickgas" "${args[@]}" --output "$work/ref.h5" --summary-json "$work/ref.json" > /dev/null
  [ "$(json "$work/ref.json" "j['run']['rounds']")" -ge 2 ] || fail "the reference run has one round only"
  "$kickgas" "${args[@]}" --output "$work/term.h5" --checkpoint-interval 0.05 --progress-interval 0.05 > /dev/null &
  pid=$!
  # SIGTERM once the second round has started (a checkpoint of replica 2 exists).
  for _ in $(seq 400); do
    ls "$work/term.h5.ckpt"/task_p0000_r000002.bin > /dev/null 2>&1 && break
    sleep 0.02
  done
  kill -0 "$pid" 2> /dev/null || fail "the run ended before it could be interrupted"
  kill -TERM "$pid"
  s=0; wait "$pid" || s=$?
  [ "$s" -eq 5 ] || fail "SIGTERM exit status $s, expected 5"
  [ ! -e "$work/term.h5" ] || fail "a result file exists after SIGTERM"
  "$kickgas" "${args[@]}" --output "$work/term.h5" --summary-json "$work/term.json" --resume > /dev/null
  "$py" "$here/compare_results.py" "$work/ref.h5" "$work/term.h5"
  [ "$(json "$work/ref.json" "j['run']['rounds'], j['points'][0]['replicas']")" = \
    "$(json "$work/term.json" "j['run']['rounds'], j['points'][0]['replicas']")" ] || fail "rounds or replicas differ"
  ;;
badinput)
  check() {  # check OPTION-NAMED-IN-MESSAGE ARGS...
    local option=$1; shift
    s=$(status_of "$kickgas" "${model[@]}" --replicas 2 "$@" --output "$work/bad.h5")
    [ "$s" -eq 2 ] || { cat "$work/err"; fail "$* gave exit status $s, expected 2"; }
    grep -q -- "$option" "$work/err" || { cat "$work/err"; fail "$* : the message does not name $option"; }
    [ ! -e "$work/bad.h5" ] || fail "$*: a result file was written"
  }
  check --target-stderr --target-stderr T_over_TE=0
  check --target-stderr --target-stderr T_over_TE
  check --target-stderr --target-stderr collisions_per_second=0.1
  check --target-stderr --target-stderr T_over_TE=0.1,T_over_TE=0.2
  check --target-stderr --target-stderr no_such_series=0.01
  grep -q "no_such_series" "$work/err" || fail "the unknown name is not named"
  check --max-walltime --max-walltime -1 --target-stderr T_over_TE=0.01
  # A mean within 2 standard errors of 0 has no relative standard error (seed 3, 2 replicas:
  # a2 = 0.0049 +- 0.0055).
  check "--target-stderr" --target-stderr a2=0.01 --seed 3
  grep -q "within 2 standard errors" "$work/err" || fail "no reason given for the unresolved mean"
  echo "bad input: exit 2, option named"
  ;;
overwrite)
  "$kickgas" "${model[@]}" --seed 1 --output "$work/a.h5" > /dev/null
  "$kickgas" "${model[@]}" --seed 1 --first-replica 1 --output "$work/b.h5" > /dev/null
  before=$(md5sum < "$work/a.h5")
  s=$(status_of "$kickgas" "${model[@]}" --seed 2 --output "$work/a.h5")
  [ "$s" -eq 2 ] || fail "run --output onto an existing file: exit status $s, expected 2"
  grep -q "$work/a.h5" "$work/err" && grep -q -- "--overwrite" "$work/err" || { cat "$work/err"; fail "message"; }
  [ "$(md5sum < "$work/a.h5")" = "$before" ] || fail "the existing file changed"
  [ ! -e "$work/a.h5.ckpt" ] || fail "a checkpoint directory was created"
  s=$(status_of "$kickgas" "${model[@]}" --seed 2 --output "$work/a.h5" --resume)
  [ "$s" -eq 2 ] || fail "--resume without checkpoints replaced a finished result (exit $s)"
  s=$(status_of "$kickgas" "${model[@]}" --seed 2 --output "$work/a.h5" --overwrite)
  [ "$s" -eq 0 ] && [ "$(md5sum < "$work/a.h5")" != "$before" ] || fail "--overwrite did not replace the file"
  "$kickgas" "${model[@]}" --seed 2 --first-replica 1 --output "$work/b.h5" --overwrite > /dev/null
  "$kickgas" merge -o "$work/m.h5" "$work/a.h5" "$work/b.h5" 2> /dev/null
  before=$(md5sum < "$work/m.h5")
  s=$(status_of "$kickgas" merge -o "$work/m.h5" "$work/a.h5" "$work/b.h5")
  [ "$s" -eq 2 ] || fail "merge -o onto an existing file: exit status $s, expected 2"
  grep -q "$work/m.h5" "$work/err" && grep -q -- "--overwrite" "$work/err" || { cat "$work/err"; fail "message"; }
  [ "$(md5sum < "$work/m.h5")" = "$before" ] || fail "the existing merge output changed"
  s=$(status_of "$kickgas" merge --overwrite -o "$work/m.h5" "$work/a.h5" "$work/b.h5")
  [ "$s" -eq 0 ] || fail "merge --overwrite: exit status $s"
  echo "overwrite: refused without --overwrite (exit 2), replaced with it"
  ;;
plan)
  "$kickgas" "${model[@]}" --seed 11 --replicas 4 --output "$work/pilot.h5" > /dev/null
  tight=T_over_TE=0.0025
  "$kickgas" plan "$work/pilot.h5" --target-stderr "$tight" --replicas 3 --json > "$work/plan.json"
  "$kickgas" plan "$work/pilot.h5" --target-stderr "$tight" --replicas 3
  "$kickgas" "${model[@]}" --seed 12 --replicas 3 --target-stderr "$tight" --summary-json "$work/run.json" > /dev/null
  "$py" - "$work/plan.json" "$work/run.json" <<'EOF'
import json, sys
plan, run = (json.load(open(f)) for f in sys.argv[1:3])
p, r = plan["points"][0], run["points"][0]
rep = r["replicas"] / p["replicas"]
cost = r["core_seconds"] / p["core_seconds"]
print(f"plan: {p['replicas']} replicas, {p['core_seconds']:.3g} core-s; run: {r['replicas']} replicas "
      f"({run['run']['rounds']} rounds), {r['core_seconds']:.3g} core-s; ratios {rep:.2f}, {cost:.2f}")
# Replicas: statistics only: the pilot's SE^2 from 64 batches is uncertain by sqrt(2/63) = 18%, the
# run's last estimate about as much, so a factor 1.5 is about 2 of those errors combined. The
# core-seconds (wall-clock time of the replicas) also follow the machine's load, which on a shared
# machine swings by more than that between the pilot and the run: printed, not checked.
assert 1 / 1.5 <= rep <= 1.5, f"replicas: run/plan = {rep:.2f}"
EOF
  ;;
*)
  fail "unknown part $part"
  ;;
esac
echo "target test $part: ok"

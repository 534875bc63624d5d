#!/usr/bin/env bash
# Tests the Slurm job scripts (jobs/) under a real, private Slurm started on this machine.
#
#   tests/slurm/run_slurm_test.sh        (as root; ctest -L slurm runs it)
#
# Starts munged, slurmctld and slurmd (Debian's slurm-wlm and munge: scripts/install-deps.sh
# installs them with KICKGAS_WITH_SLURM=1) with a throw-away configuration in a temporary
# directory: one node (this machine, 127.0.0.1, min(2, nproc) CPUs), select/cons_tres,
# proctrack/linuxproc, no cgroups, no accounting, SlurmUser=root, a fresh munge key and free
# ports. Nothing outside the temporary directory is touched; SLURM_CONF points the clients there.
# Then it submits jobs/scans/smoke.tsv with jobs/submit_scan.sh: a 2-task array (disjoint
# replicas of the same two points) and its merge job (afterany), sends task 0 the time-limit
# signal (SIGUSR1 to the batch shell, as --signal=B:USR1@120 would) so that it checkpoints,
# requeues itself and resumes, waits for the merge (timeout KICKGAS_SLURM_TIMEOUT, default 300 s),
# checks the merged file with h5py (2 points, replicas 0 and 1 of each, the series behind the
# means, the resumed task) and the figures and report the merge job wrote, and stops the daemons
# it started (by their pids).
#
# The kickgas binary: KICKGAS_BINARY (ctest passes build/kickgas). If it cannot yet write a
# result file (run --output) or merge, or KICKGAS_TEST_STANDIN=1, the stand-in
# tests/slurm/fake_kickgas.py runs instead; the test says which. KICKGAS_SLURM_TEST_REQUEUE=0
# skips the signal/requeue part. KEEP=1 keeps the temporary directory. Exit 0 pass, 1 fail,
# 77 skipped (not root, or Slurm/munge not installed).
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
timeout=${KICKGAS_SLURM_TIMEOUT:-300}
say() { echo "slurm-test: $*"; }
fail() { say "FAIL: $*"; exit 1; }

[ "$(id -u)" -eq 0 ] || { say "SKIP: needs root (SlurmUser=root)"; exit 77; }
for exe in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$exe" >/dev/null || { say "SKIP: $exe not found (KICKGAS_WITH_SLURM=1 scripts/install-deps.sh)"; exit 77; }
done

work=$(mktemp -d /tmp/kickgas-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null
  done
  if [ "${KEEP:-0}" = 1 ]; then say "kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT

# ---- the kickgas binary, or the stand-in ---------------------------------------------------
bin=${KICKGAS_BINARY:-$repo/build/kickgas}
mode=real
if [ "${KICKGAS_TEST_STANDIN:-0}" = 1 ] || [ ! -x "$bin" ]; then
  mode=standin
else
  mkdir -p "$work/probe"
  if ! (cd "$work/probe" && "$bin" run --config "$repo/jobs/scans/smoke.ini" --alpha 0.9 --quiet \
        --output probe.h5 >probe.log 2>&1 && [ -e probe.h5 ] &&
        "$bin" merge -o merged.h5 probe.h5 >>probe.log 2>&1 && [ -e merged.h5 ]); then
    cat "$work/probe/probe.log"
    fail "$bin cannot run and merge the smoke scan (a stand-in is used only with KICKGAS_TEST_STANDIN=1)"
  fi
fi
if [ "$mode" = standin ]; then
  bin="$here/fake_kickgas.py"
  export FAKE_KICKGAS_SECONDS=${FAKE_KICKGAS_SECONDS:-10}
  say "using the stand-in $bin (kickgas run --output / merge not available, or KICKGAS_TEST_STANDIN=1)"
else
  export KICKGAS_RUN_ARGS="${KICKGAS_RUN_ARGS:---production 10000}"
  say "using $bin ($KICKGAS_RUN_ARGS so that task 0 is still running when signalled)"
fi

# ---- munge and slurm ------------------------------------------------------------------------
mkdir -p "$work/munge" "$work/state" "$work/spool" "$work/log"
chmod 711 "$work/munge"
mungekey -c -k "$work/munge/munge.key" -b 1024 >/dev/null || fail "mungekey"
chmod 600 "$work/munge/munge.key"
sock="$work/munge/munge.socket.2"
munged --socket="$sock" --key-file="$work/munge/munge.key" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/log/munged.log" --seed-file="$work/munge/munged.seed" --force || fail "munged did not start"
for _ in $(seq 50); do [ -s "$work/munge/munged.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/munge/munged.pid")")

read -r port1 port2 < <(/usr/bin/python3 -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])')
host=$(hostname)
cpus=$(nproc); [ "$cpus" -gt 2 ] && cpus=2
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=kickgastest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port1
SlurmdPort=$port2
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=kgnode NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=kgnode Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -c -f "$SLURM_CONF" || fail "slurmctld did not start"
for _ in $(seq 50); do [ -s "$work/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmctld.pid")")
slurmd -N kgnode -f "$SLURM_CONF" || fail "slurmd did not start"
for _ in $(seq 50); do [ -s "$work/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmd.pid")")
for _ in $(seq 60); do
  state=$(sinfo -h -N -o %t 2>/dev/null | head -n 1)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || { tail -n 20 "$work/log/slurmctld.log" "$work/log/slurmd.log"; fail "node not idle ($state)"; }
say "slurm up: node kgnode, $cpus CPUs, ports $port1/$port2, config $SLURM_CONF"

# ---- submit the smoke scan ------------------------------------------------------------------
t0=$(date +%s)
out="$work/out"
export KICKGAS_CHECKPOINT_GRACE=3
sub=$("$repo/jobs/submit_scan.sh" "$repo/jobs/scans/smoke.tsv" --out "$out" --bin "$bin" --time 00:10:00) ||
  fail "submit_scan.sh: $sub"
echo "$sub"
eval "$(echo "$sub" | grep '^array=')"
[ -n "${array:-}" ] && [ -n "${merge:-}" ] || fail "no job ids in: $sub"

job_state() { scontrol -o show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
deadline=$((t0 + timeout))

if [ "${KICKGAS_SLURM_TEST_REQUEUE:-1}" = 1 ]; then
  until [ "$(job_state "${array}_0")" = RUNNING ]; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "task 0 never ran"
    sleep 0.5
  done
  sleep 2
  say "sending SIGUSR1 to the batch shell of ${array}_0 (as --signal=B:USR1@120 does before the time limit)"
  scancel --signal=USR1 --batch "${array}_0" || fail "scancel --signal"
fi

released=0
while :; do
  # A requeued job waits (BeginTime) before it is eligible again; release task 0 at once.
  if [ "$released" = 0 ] && scontrol -o show job "${array}_0" 2>/dev/null | grep -q "JobState=PENDING.*Reason=BeginTime"; then
    # slurmd refuses to relaunch a job within the second its old credential was revoked
    # ("Job credential revoked" kills the job for good): let that second pass first.
    sleep 3
    scontrol update JobId="${array}_0" StartTime=now && released=1 && say "released the requeued ${array}_0 (StartTime=now)"
  fi
  s=$(job_state "$merge")
  case $s in
    COMPLETED) break ;;
    FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE)
      cat "$out"/logs/*.out; fail "merge job $merge ended $s" ;;
  esac
  [ "$(date +%s)" -lt "$deadline" ] || { squeue; cat "$out"/logs/*.out; fail "timeout after ${timeout}s (merge job $s)"; }
  sleep 1
done
say "array and merge finished in $(( $(date +%s) - t0 )) s"
for f in "$out"/logs/*.out; do echo "---- $(basename "$f")"; cat "$f"; done

# ---- checks -------------------------------------------------------------------------------
[ -e "$out/task_${array}_0.h5" ] && [ -e "$out/task_${array}_1.h5" ] || fail "task results missing"
[ -e "$out/merged.h5" ] || fail "no merged.h5"
if [ "${KICKGAS_SLURM_TEST_REQUEUE:-1}" = 1 ]; then
  log0="$out/logs/task_${array}_0.out"
  grep -q "SIGUSR1" "$log0" || fail "task 0 did not see the signal"
  grep -q "requeueing" "$log0" || fail "task 0 did not requeue itself"
  grep -q "restart 1" "$log0" || fail "task 0 did not restart"
  grep -q -- "--resume" "$log0" || fail "task 0 did not resume"
  [ "$(scontrol -o show job "${array}_0" | sed -n 's/.*Restarts=\([0-9]*\).*/\1/p')" -ge 1 ] || fail "Restarts = 0"
fi
/usr/bin/python3 - "$out" "$array" "$mode" "${KICKGAS_SLURM_TEST_REQUEUE:-1}" <<'EOF' || fail "merged file check"
import math, os, sys
import h5py, numpy as np
out, array, mode, requeue = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4] == "1"
with h5py.File(os.path.join(out, "merged.h5"), "r") as f:
    pts = f["points"]
    got = sorted((float(pts[p].attrs["alpha"]), float(pts[p].attrs["phi"])) for p in pts)
    assert got == [(0.5, 0.2), (0.9, 0.2)], got
    for p in pts.values():
        reps = sorted(int(r) for r in p["replicas"]["replica"][()])
        assert reps == [0, 1], reps
        assert int(p.attrs["replicas"]) == 2
        for name in ("T_over_TE", "omega_over_omegaE", "Z"):
            s = p["replicas"]["series"][name][()]
            assert s.shape[0] == 2, s.shape
            v = s[np.isfinite(s)]
            m = p["observables"][name][()]
            assert abs(m[0] - v.mean()) <= 1e-12 * max(1.0, abs(v.mean())), (name, m, v.mean())
            assert int(m[2]) == v.size
    print(f"slurm-test: merged.h5: points {got}, replicas [0, 1] each, means match the series")
if mode == "standin" and requeue:
    with h5py.File(os.path.join(out, f"task_{array}_0.h5"), "r") as f:
        assert "resumed_from" in f["parameters"].attrs, "task 0 did not resume from its checkpoint"
        print(f"slurm-test: task 0 resumed from its checkpoint at {f['parameters'].attrs['resumed_from']} s")
EOF
[ -s "$out/report.html" ] || fail "the merge job wrote no report.html"
ls "$out"/figures/*.png >/dev/null 2>&1 || fail "the merge job wrote no figures"
say "PASS ($mode binary, $(( $(date +%s) - t0 )) s)"
exit 0

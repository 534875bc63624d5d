#!/usr/bin/env bash
# Merges the task results of a scan and draws its figures and report. Submitted by
# jobs/submit_scan.sh with --dependency=afterany:<array job id>, so it runs once every task of
# the array has ended (whether it succeeded or not); docs/jobs.md.
#
#   sbatch --dependency=afterany:ARRAYID jobs/merge.sbatch OUTDIR ARRAYID EXPECTED_TASKS
#
# Writes OUTDIR/merged.h5 (kickgas merge -o merged.h5 task_ARRAYID_*.h5), then, unless
# KICKGAS_ANALYSIS=0, OUTDIR/figures/*.png and OUTDIR/report.html with /usr/bin/python3 (an
# analysis failure is reported but does not fail the merge). Exit status: 0 all tasks merged,
# 1 merge failed, 3 merged but some task results are missing (listed in the log).
#SBATCH --job-name=kickgas-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -uo pipefail

outdir=${1:?usage: merge.sbatch OUTDIR ARRAYID EXPECTED_TASKS}
array=${2:?usage: merge.sbatch OUTDIR ARRAYID EXPECTED_TASKS}
expected=${3:-0}
bin=${KICKGAS_BIN:-kickgas}
analysis=${KICKGAS_ANALYSIS_DIR:-}
cd "$outdir" || exit 1
# afterany can be satisfied by a task that was requeued (checkpointed before its time limit) and
# has not run again yet: wait until no task of the array is pending or running any more.
wait_limit=${KICKGAS_MERGE_WAIT:-86400}
waited=0
while command -v squeue > /dev/null && [ -n "$(squeue -h -j "$array" -o %i 2> /dev/null)" ]; do
  if [ "$waited" -ge "$wait_limit" ]; then
    echo "merge: tasks of array $array still queued after ${waited} s; merging what is there" >&2
    break
  fi
  sleep 5
  waited=$((waited + 5))
done
shopt -s nullglob
inputs=(task_"${array}"_*.h5)
echo "merge: $(date '+%F %T') ${#inputs[@]} of $expected task results in $outdir"
status=0
missing=()
for ((t = 0; t < expected; t++)); do
  [ -e "task_${array}_${t}.h5" ] || missing+=("$t")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "merge: missing task results (see their logs): ${missing[*]}" >&2
  status=3
fi
if [ ${#inputs[@]} -eq 0 ]; then
  echo "merge: nothing to merge" >&2
  exit 1
fi
# --overwrite: after rerunning failed tasks the merge job runs again over all task files.
"$bin" merge --overwrite -o merged.h5 "${inputs[@]}" || { echo "merge: kickgas merge failed" >&2; exit 1; }
echo "merge: wrote $outdir/merged.h5"
if [ "${KICKGAS_ANALYSIS:-1}" != 0 ] && [ -n "$analysis" ]; then
  if /usr/bin/python3 "$analysis/figures.py" merged.h5 --out figures &&
     /usr/bin/python3 "$analysis/report.py" merged.h5 --out report.html; then
    echo "merge: wrote $outdir/figures/ and $outdir/report.html"
  else
    echo "merge: the analysis failed (the merged file is fine)" >&2
  fi
fi
exit "$status"

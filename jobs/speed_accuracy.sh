#!/usr/bin/env bash
# Runs the speed-accuracy study (docs/speed-vs-accuracy.md) on a workstation, then analyses it.
#
#   jobs/speed_accuracy.sh [--out DIR] [--bin KICKGAS] [--jobs P] [--no-analysis]
#                          [--doc FILE] [TABLE ...]
#
#   TABLE    scan tables (format in docs/jobs.md; default jobs/scans/speed-accuracy-{K,N,knobs,3D}.tsv,
#            in this order)
#   --out    directory for the result files and logs (default results/speed-accuracy)
#   --bin    the kickgas binary (default build/kickgas, else kickgas on PATH)
#   --jobs   rows run at once, each a single-process kickgas run (default 1)
#   --doc    the page analysis/speed_accuracy.py writes (default docs/speed-vs-accuracy.md;
#            its figures go to the directory named like it without .md)
#
# Every row of every table is one `kickgas run` with the table's common options (its "#config:"
# line), writing DIR/<table name>_<row>.h5; a row whose result exists is skipped, so rerunning
# after an interruption redoes only what is missing. Rows are not merged: rows of one table differ
# in K, N or another knob, and kickgas merge would pool them. DIR/<table name>_<row>.h5.cpu holds
# the row's user and system CPU seconds. Then
# analysis/speed_accuracy.py DIR/*.h5 writes the page. Environment: KICKGAS_RUN_ARGS (extra
# options for every row), KICKGAS_NICE (niceness of the runs, default 10).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
# shellcheck source=table.sh
. "$here/table.sh"
usage() { sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
out=results/speed-accuracy
bin=""
jobs=1
analysis=1
doc="$repo/docs/speed-vs-accuracy.md"
tables=()
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --doc) doc=$2; shift 2 ;;
    --no-analysis) analysis=0; shift ;;
    -h|--help) usage ;;
    -*) echo "speed_accuracy: unknown option $1" >&2; usage ;;
    *) tables+=("$1"); shift ;;
  esac
done
[ ${#tables[@]} -gt 0 ] || tables=("$here"/scans/speed-accuracy-{K,N,knobs,3D}.tsv)
if [ -z "$bin" ]; then
  if [ -x "$repo/build/kickgas" ]; then bin="$repo/build/kickgas"; else bin=$(command -v kickgas || true); fi
fi
[ -n "$bin" ] || { echo "speed_accuracy: no kickgas binary (build it, or pass --bin)" >&2; exit 2; }
mkdir -p "$out/logs"

failed=0
running=0
reap() {   # wait for one running row; count it if it failed
  if ! wait -n; then failed=$((failed + 1)); fi
  running=$((running - 1))
}
for table in "${tables[@]}"; do
  [ -r "$table" ] || { echo "speed_accuracy: cannot read table $table" >&2; exit 2; }
  name=$(basename "$table" .tsv)
  config=$(scan_table_config "$table")
  row=0
  while read -r alphas phis replicas first seed extra; do
    result="$out/${name}_$row.h5"
    log="$out/logs/${name}_$row.out"
    row=$((row + 1))
    [ -e "$result" ] && continue
    read -ra extra_args <<<"${extra:-} ${KICKGAS_RUN_ARGS:-}"
    cmd=(nice -n "${KICKGAS_NICE:-10}" "$bin" run --alpha "$alphas" --phi "$phis"
         --replicas "$replicas" --first-replica "$first" --seed "$seed" --quiet)
    [ -n "$config" ] && cmd+=(--config "$config")
    cmd+=("${extra_args[@]}" --output "$result.part")
    echo "speed_accuracy: $(date '+%T') ${cmd[*]}"
    # The result appears under its final name only when the run succeeded; beside it RESULT.cpu
    # holds the run's user and system CPU seconds (the cost analysis uses them: on a shared
    # machine wall-clock time measures the load as much as the run).
    (
      TIMEFORMAT='%3U %3S'
      { time "${cmd[@]}" </dev/null >"$log" 2>&1; } 2>"$result.cpu.part"
      mv "$result.cpu.part" "$result.cpu" && mv "$result.part" "$result"
    ) &
    running=$((running + 1))
    [ "$running" -lt "$jobs" ] || reap
  done < <(scan_table_rows "$table")
done
while [ "$running" -gt 0 ]; do reap; done
[ "$failed" -eq 0 ] || echo "speed_accuracy: $failed rows failed (logs in $out/logs)" >&2
if [ "$analysis" = 1 ]; then
  shopt -s nullglob
  inputs=("$out"/*.h5)
  [ ${#inputs[@]} -gt 0 ] || { echo "speed_accuracy: no results" >&2; exit 1; }
  /usr/bin/python3 "$repo/analysis/speed_accuracy.py" "${inputs[@]}" --doc "$doc"
fi
[ "$failed" -eq 0 ] || exit 3

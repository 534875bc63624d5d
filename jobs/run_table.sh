#!/usr/bin/env bash
# Runs a scan table on a workstation with mpirun (no Slurm), then merges and analyses it.
#
#   jobs/run_table.sh TABLE [--out DIR] [--config INI] [--np P] [--bin KICKGAS] [--resume]
#                     [--no-analysis]
#
#   TABLE    the same table as jobs/submit_scan.sh (format in docs/jobs.md)
#   --out    directory for results and logs (default results/<table name>-local)
#   --config INI with the options common to every row (default: the table's "#config:" line,
#            else TABLE with .ini, if it exists)
#   --np     MPI ranks (default: the number of cores, nproc); P = 1 runs kickgas without mpirun
#   --resume pass --resume to the rows without a result file (done anyway when a row's checkpoint
#            DIR/task_local_<row>.h5.ckpt exists; without a checkpoint kickgas starts afresh)
#
# Rows run one after another, each on all P ranks, writing DIR/task_local_<row>.h5; a row whose
# result exists is skipped, so rerunning after an interruption redoes only what is missing.
# Then kickgas merge -o DIR/merged.h5 DIR/task_local_*.h5, kickgas summary (the table),
# analysis/figures.py and analysis/report.py (DIR/figures/, DIR/report.html). Environment:
# KICKGAS_RUN_ARGS (extra options for every row), KICKGAS_MPIRUN (default mpirun; e.g.
# "mpirun --oversubscribe"); as root, OMPI_ALLOW_RUN_AS_ROOT(_CONFIRM) are set for Open MPI.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
# shellcheck source=table.sh
. "$here/table.sh"
usage() { sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 1 ] || usage
table=$1
shift
[ -r "$table" ] || { echo "run_table: cannot read table $table" >&2; exit 2; }
name=$(basename "$table" .tsv)
out="results/$name-local"
# Common options: --config, else the table's default (jobs/table.sh).
config=$(scan_table_config "$table")
np=$(nproc 2>/dev/null || echo 1)
bin=""
resume=0
analysis=1
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --np) np=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --resume) resume=1; shift ;;
    --no-analysis) analysis=0; shift ;;
    -h|--help) usage ;;
    *) echo "run_table: unknown option $1" >&2; usage ;;
  esac
done
if [ -z "$bin" ]; then
  if [ -x "$repo/build/kickgas" ]; then bin="$repo/build/kickgas"; else bin=$(command -v kickgas || true); fi
fi
[ -n "$bin" ] || { echo "run_table: no kickgas binary (build it, or pass --bin)" >&2; exit 2; }
mkdir -p "$out/logs"
read -ra mpirun <<<"${KICKGAS_MPIRUN:-mpirun}"
if [ "$(id -u)" -eq 0 ]; then   # Open MPI refuses root unless told (containers, CI)
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi

row=0
failed=0
while read -r alphas phis replicas first seed extra; do
  result="$out/task_local_$row.h5"
  if [ -e "$result" ]; then
    echo "run_table: row $row done ($result)"
    row=$((row + 1))
    continue
  fi
  read -ra extra_args <<<"${extra:-} ${KICKGAS_RUN_ARGS:-}"
  cmd=("$bin" run --alpha "$alphas" --phi "$phis" --replicas "$replicas" --first-replica "$first"
       --seed "$seed" --output "$result" --progress-interval 60)
  [ -n "$config" ] && cmd+=(--config "$config")
  cmd+=("${extra_args[@]}")
  if [ "$resume" = 1 ] || [ -e "$result.ckpt" ]; then cmd+=(--resume); fi   # kickgas keeps OUT.ckpt
  [ "$np" -gt 1 ] && cmd=("${mpirun[@]}" -np "$np" "${cmd[@]}")
  echo "run_table: $(date '+%T') row $row: ${cmd[*]}"
  if ! "${cmd[@]}" </dev/null >"$out/logs/task_local_$row.out" 2>&1; then
    echo "run_table: row $row failed; see $out/logs/task_local_$row.out" >&2
    failed=$((failed + 1))
  fi
  row=$((row + 1))
done < <(scan_table_rows "$table")

shopt -s nullglob
inputs=("$out"/task_local_*.h5)
[ ${#inputs[@]} -gt 0 ] || { echo "run_table: no results to merge" >&2; exit 1; }
"$bin" merge --overwrite -o "$out/merged.h5" "${inputs[@]}"   # a rerun merges again
echo "run_table: wrote $out/merged.h5 (${#inputs[@]} of $row rows)"
"$bin" summary "$out/merged.h5" || true
if [ "$analysis" = 1 ]; then
  /usr/bin/python3 "$repo/analysis/figures.py" "$out/merged.h5" --out "$out/figures"
  /usr/bin/python3 "$repo/analysis/report.py" "$out/merged.h5" --out "$out/report.html"
fi
[ "$failed" -eq 0 ] || { echo "run_table: $failed rows failed" >&2; exit 3; }

#!/usr/bin/env bash
# Submits a scan table as a Slurm job array plus the merge job that waits for it.
#
#   jobs/submit_scan.sh TABLE [--out DIR] [--config INI] [--ntasks N] [--time T] [--bin KICKGAS]
#                       [-- more sbatch options]
#
#   TABLE      whitespace table, one row per array task (jobs/scans/*.tsv; format in docs/jobs.md)
#   --out      directory for results and logs (default results/<table name>)
#   --config   INI file with the options common to every row (default: the table's "#config:"
#              line, else TABLE with .ini instead of .tsv when it exists)
#   --ntasks   MPI ranks per array task (default 1; the replicas of a row are spread over them)
#   --time     time limit per task (default 04:00:00); tasks that hit it checkpoint and requeue
#   --bin      the kickgas binary (default: build/kickgas of this repository, else kickgas on PATH)
#
# Prints the array and merge job ids. Results: DIR/task_<array>_<task>.h5, DIR/merged.h5,
# DIR/figures/, DIR/report.html; logs in DIR/logs/.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
# shellcheck source=table.sh
. "$here/table.sh"
usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 1 ] || usage
table=$1
shift
[ -r "$table" ] || { echo "submit_scan: cannot read table $table" >&2; exit 2; }
table=$(cd "$(dirname "$table")" && pwd)/$(basename "$table")
name=$(basename "$table" .tsv)
out="results/$name"
# Common options: --config, else the table's default (jobs/table.sh).
config=$(scan_table_config "$table")
ntasks=1
time=04:00:00
bin=""
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --ntasks) ntasks=$2; shift 2 ;;
    --time) time=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --) shift; break ;;
    -h|--help) usage ;;
    *) echo "submit_scan: unknown option $1" >&2; usage ;;
  esac
done
if [ -z "$bin" ]; then
  if [ -x "$repo/build/kickgas" ]; then bin="$repo/build/kickgas"; else bin=$(command -v kickgas || true); fi
fi
[ -n "$bin" ] || { echo "submit_scan: no kickgas binary (build it, or pass --bin)" >&2; exit 2; }
case $bin in /*) ;; *) bin="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")" ;; esac
[ -z "$config" ] || config=$(cd "$(dirname "$config")" && pwd)/$(basename "$config")
rows=$(scan_table_rows "$table" | wc -l)
[ "$rows" -gt 0 ] || { echo "submit_scan: $table has no rows" >&2; exit 2; }
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
export KICKGAS_BIN=$bin KICKGAS_ANALYSIS_DIR="$repo/analysis"

array=$(sbatch --parsable --array="0-$((rows - 1))" --ntasks="$ntasks" --time="$time" \
  --output="$out/logs/task_%A_%a.out" --export=ALL "$@" \
  "$here/scan_array.sbatch" "$table" "$out" ${config:+"$config"})
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterany:$array" --output="$out/logs/merge_%j.out" --export=ALL "$@" \
  "$here/merge.sbatch" "$out" "$array" "$rows")
merge=${merge%%;*}
echo "submit_scan: $rows tasks in array $array, merge job $merge; results in $out"
echo "array=$array merge=$merge out=$out"

# Shared by run_table.sh and submit_scan.sh (sourced): reading a scan table.
# (scan_array.sbatch runs from Slurm's spool copy and cannot source this file.)

# The rows of TABLE: every line that is neither blank nor a comment.
scan_table_rows() { awk '!/^[[:space:]]*(#|$)/' "$1"; }

# The default common options of TABLE: its "#config: FILE" line (relative to the table), else
# TABLE with .ini instead of .tsv when it exists, else nothing.
scan_table_config() {
  local table=$1 config
  config=$(sed -n 's/^#[[:space:]]*config:[[:space:]]*\([^[:space:]]*\).*/\1/p' "$table" | head -n 1)
  if [ -n "$config" ]; then
    echo "$(dirname "$table")/$config"
  elif [ -e "${table%.tsv}.ini" ]; then
    echo "${table%.tsv}.ini"
  fi
}

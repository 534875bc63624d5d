#!/usr/bin/env bash
# The H5MD particles groups (--trajectory-interval, --snapshot-times; docs/output-format.md,
# "Particles") and the movie (analysis/movie.py), one part per ctest:
#   mdanalysis  a tiny 3D trajectory read with MDAnalysis: positions, velocities, box, time, step
#               as h5py reads them from the file
#   layout      2D, 2 points x 2 replicas: the H5MD 1.1 layout (h5py); 1 and 2 ranks give identical
#               files; merging two runs of disjoint replicas gives the particles of one run
#   movie       a few frames of a tiny 2D and 3D run rendered to MP4 and GIF
#   badinput    out-of-range --trajectory-interval and a trajectory too large for memory: exit 2
# Usage: particles_test.sh KICKGAS_BINARY PART
set -euo pipefail
kickgas=$1
part=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 PYTHONWARNINGS=ignore MPLBACKEND=Agg
py=/usr/bin/python3
tiny=(run --seed 5 --equilibration 5 --production 20 --batches 4 --quiet)

case "$part" in
  mdanalysis)
    "$kickgas" "${tiny[@]}" --alpha 0.7 --N 64 --dim 3 --phi 0.2 --trajectory-interval 2 --output "$work/t3.h5" > /dev/null
    $py "$here/check_particles.py" layout "$work/t3.h5" 2
    $py "$here/check_particles.py" mdanalysis "$work/t3.h5"
    ;;
  layout)
    args=("${tiny[@]}" --alpha 0.5,0.9 --N 64 --phi 0.3 --trajectory-interval 3 --snapshot-times 0.5,7.25
          --observables snapshot)
    mpiexec -n 1 "$kickgas" "${args[@]}" --replicas 2 --output "$work/one.h5" > /dev/null
    mpiexec -n 2 --oversubscribe "$kickgas" "${args[@]}" --replicas 2 --output "$work/two.h5" > /dev/null
    $py "$here/check_particles.py" layout "$work/one.h5" 3 0.5,7.25
    $py "$here/compare_results.py" "$work/one.h5" "$work/two.h5"
    "$kickgas" "${args[@]}" --replicas 1 --output "$work/a.h5" > /dev/null
    "$kickgas" "${args[@]}" --replicas 1 --first-replica 1 --output "$work/b.h5" > /dev/null
    "$kickgas" merge -o "$work/merged.h5" "$work/b.h5" "$work/a.h5" > /dev/null
    $py - "$work/one.h5" "$work/merged.h5" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1]) as a, h5py.File(sys.argv[2]) as b:
    names = []
    a["particles"].visit(names.append)
    other = []
    b["particles"].visit(other.append)
    assert sorted(names) == sorted(other), (names, other)
    for n in names:
        if isinstance(a["particles"][n], h5py.Dataset):
            assert np.array_equal(a["particles"][n][()], b["particles"][n][()]), n
print("merge keeps the particles: ok")
PY
    ;;
  movie)
    "$kickgas" "${tiny[@]}" --alpha 0.7 --N 64 --phi 0.3 --trajectory-interval 1 --output "$work/t2.h5" > /dev/null
    "$kickgas" "${tiny[@]}" --alpha 0.7 --N 64 --dim 3 --phi 0.2 --trajectory-interval 2 --output "$work/t3.h5" > /dev/null
    $py "$here/../analysis/movie.py" "$work/t2.h5" --out "$work/m2.mp4" --last 4 --dpi 60 --still "$work/s2.png"
    $py "$here/../analysis/movie.py" "$work/t3.h5" --out "$work/m3.gif" --last 1 --dpi 60 --local 2
    for f in m2.mp4 s2.png m3.gif; do
      size=$(stat -c %s "$work/$f")
      [ "$size" -gt 10000 ] || { echo "movie test: $f has only $size bytes"; exit 1; }
    done
    # A 5-frame MP4: ffprobe counts the frames.
    frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$work/m2.mp4")
    [ "$frames" = 5 ] || { echo "movie test: m2.mp4 has $frames frames, expected 5"; exit 1; }
    if $py "$here/../analysis/movie.py" "$work/t2.h5" --out "$work/x.gif" --replica 7 2> "$work/err"; then
      echo "movie test: an unknown replica was accepted"; exit 1
    fi
    grep -q "no particles group 'point_000_replica_0007'" "$work/err" || { cat "$work/err"; exit 1; }
    ;;
  badinput)
    expect_refused() {  # expect_refused TEXT ARGS...: exit 2, the message contains TEXT, no file
      local text=$1; shift
      set +e
      "$kickgas" "${tiny[@]}" --phi 0.3 "$@" --output "$work/bad.h5" > /dev/null 2> "$work/err"
      local rc=$?
      set -e
      [ $rc -eq 2 ] || { echo "expected exit 2, got $rc: $*"; cat "$work/err"; exit 1; }
      grep -qF -- "$text" "$work/err" || { echo "message lacks '$text':"; cat "$work/err"; exit 1; }
      [ ! -e "$work/bad.h5" ] || { echo "a refused run wrote a file"; exit 1; }
    }
    n=(--N 64)
    expect_refused "--trajectory-interval -1: out of range; allowed 0 (off) or >= --sample-interval (1)" --trajectory-interval -1 "${n[@]}"
    expect_refused "--trajectory-interval 0.5: out of range" --trajectory-interval 0.5 "${n[@]}"
    expect_refused "--trajectory-interval 0.1: out of range; allowed 0 (off) or >= --sample-interval (0.2)" --trajectory-interval 0.1 --sample-interval 0.2 "${n[@]}"
    expect_refused "MiB, held in memory on every rank; allowed at most 1024 MiB" --N 1000000 --trajectory-interval 1
    expect_refused "--trajectory-interval with --target-stderr" --trajectory-interval 2 --target-stderr T=0.1 "${n[@]}"
    "$kickgas" "${tiny[@]}" --N 64 --phi 0.3 --trajectory-interval 0.2 --sample-interval 0.2 --output "$work/ok.h5" > /dev/null
    $py "$here/check_particles.py" layout "$work/ok.h5" 0.2
    ;;
  *)
    echo "usage: particles_test.sh KICKGAS_BINARY mdanalysis|layout|movie|badinput" >&2
    exit 2
    ;;
esac
echo "particles test $part: ok"

#!/usr/bin/python3
"""Stand-in for the kickgas binary in the job-script tests, for when `kickgas run --output`,
`--resume` or `kickgas merge` are not available yet (tests/slurm/run_slurm_test.sh uses it when
KICKGAS_TEST_STANDIN=1 or the real binary cannot write a result file).

    fake_kickgas.py run --alpha A --phi P --replicas R --first-replica F --seed S --output OUT.h5
                        [--resume] [--config INI] [any other option VALUE]
    fake_kickgas.py merge -o OUT.h5 IN.h5 ...

`run` writes a synthetic result file (tests/analysis/make_fake_result.py) with replicas
F .. F+R-1 after sleeping FAKE_KICKGAS_SECONDS (default 0). SIGUSR1 or SIGTERM writes the
checkpoint OUT.h5.ckpt (the elapsed time; kickgas keeps its checkpoints under the same name);
SIGTERM then exits with status 4. `--resume` continues from that checkpoint and records
parameters/resumed_from = the checkpoint's elapsed time, so a test can see that a requeued task
resumed. `merge` unites points and concatenates the replicas of equal (alpha, phi) points,
refusing a duplicated (point, replica, seed), as `kickgas merge` does.
"""
import math
import os
import signal
import sys
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "analysis"))
import make_fake_result  # noqa: E402


def parse(argv):
    opts, flags, i = {}, set(), 0
    while i < len(argv):
        a = argv[i]
        if not a.startswith("--"):
            raise SystemExit(f"fake_kickgas: unexpected argument {a}")
        key = a[2:]
        if key in ("resume", "quiet", "keep-mean-kick"):
            flags.add(key)
            i += 1
        else:
            opts[key] = argv[i + 1]
            i += 2
    return opts, flags


def run(argv):
    opts, flags = parse(argv)
    out = opts.get("output")
    if not out:
        print("fake_kickgas run: error: --output is required here", file=sys.stderr)
        return 2
    alphas = [float(x) for x in opts.get("alpha", "0.9").split(",")]
    phis = [float(x) for x in opts.get("phi", "0.2").split(",")]
    replicas = int(opts.get("replicas", "1"))
    first = int(opts.get("first-replica", "0"))
    seed = int(opts.get("seed", "1"))
    total = float(os.environ.get("FAKE_KICKGAS_SECONDS", "0"))
    ckpt = out + ".ckpt"
    elapsed, resumed_from = 0.0, None
    if "resume" in flags and os.path.exists(ckpt):
        with open(ckpt) as f:
            elapsed = resumed_from = float(f.read().strip() or 0)
        print(f"fake_kickgas: resuming from {ckpt} at {elapsed:.1f} s", flush=True)
    state = {"elapsed": elapsed, "stop": False}

    def checkpoint(signum, frame):
        with open(ckpt + ".tmp", "w") as f:
            f.write(f"{state['elapsed']:.3f}\n")
        os.replace(ckpt + ".tmp", ckpt)
        print(f"fake_kickgas: signal {signum}: checkpoint at {state['elapsed']:.1f} s", flush=True)
        if signum == signal.SIGTERM:
            state["stop"] = True

    signal.signal(signal.SIGUSR1, checkpoint)
    signal.signal(signal.SIGTERM, checkpoint)
    t0 = time.monotonic() - elapsed
    while state["elapsed"] < total:
        if state["stop"]:
            return 4
        time.sleep(0.1)
        state["elapsed"] = time.monotonic() - t0
    tmp = out + ".tmp"
    make_fake_result.make_fake_result(tmp, alphas=alphas, phis=phis, N=int(opts.get("N", "200")),
                                      replicas=replicas, batches=4, thermo_only=True, seed=seed)
    with h5py.File(tmp, "r+") as f:
        f["parameters"].attrs["seed"] = np.uint64(seed)
        f["parameters"].attrs["first_replica"] = np.int64(first)
        f["parameters"].attrs["code_version"] = "fake_kickgas"
        if resumed_from is not None:
            f["parameters"].attrs["resumed_from"] = f"{resumed_from:.3f}"
        for name in f["points"]:
            f["points"][name]["replicas"]["replica"][...] = np.arange(first, first + replicas)
            f["points"][name].attrs["seed"] = np.uint64(seed)
    os.replace(tmp, out)
    if os.path.exists(ckpt):
        os.remove(ckpt)
    print(f"fake_kickgas: wrote {out}", flush=True)
    return 0


def _estimate(data):
    v = data[np.isfinite(data)]
    se = v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else math.nan
    return np.array([v.mean() if v.size else math.nan, se, v.size], float)


def _pad(a, width):
    if a.shape[1] >= width:
        return a
    return np.concatenate([a, np.full((a.shape[0], width - a.shape[1]), np.nan)], axis=1)


def merge(argv):
    argv = [a for a in argv if a != "--overwrite"]  # the stand-in always replaces OUT.h5
    if len(argv) < 3 or argv[0] != "-o":
        print("usage: fake_kickgas.py merge -o OUT.h5 IN.h5 ...", file=sys.stderr)
        return 2
    out, inputs = argv[1], argv[2:]
    tmp = out + ".tmp"
    seen = set()
    with h5py.File(tmp, "w") as dst:
        index = {}
        for path in inputs:
            with h5py.File(path, "r") as src:
                if "h5md" not in dst:
                    src.copy("h5md", dst)
                    src.copy("parameters", dst)
                    dst.create_group("points")
                for name in src["points"]:
                    sp = src["points"][name]
                    key = (float(sp.attrs["alpha"]), float(sp.attrs["phi"]))
                    seed = int(sp.attrs.get("seed", 0))
                    for r in sp["replicas"]["replica"][()]:
                        if (key, int(r), seed) in seen:
                            print(f"fake_kickgas merge: error: duplicated point {key} replica {r} seed {seed}",
                                  file=sys.stderr)
                            return 5
                        seen.add((key, int(r), seed))
                    if key not in index:
                        index[key] = f"point_{len(index):03d}"
                        src.copy(sp, dst["points"], name=index[key])
                        continue
                    dp = dst["points"][index[key]]
                    for ds in list(sp["replicas"].keys()):
                        if isinstance(sp["replicas"][ds], h5py.Dataset):
                            joined = np.concatenate([dp["replicas"][ds][()], sp["replicas"][ds][()]])
                            del dp["replicas"][ds]
                            dp["replicas"].create_dataset(ds, data=joined)
                    for s in sp["replicas"]["series"]:
                        a, b = dp["replicas"]["series"][s][()], sp["replicas"]["series"][s][()]
                        w = max(a.shape[1], b.shape[1])
                        joined = np.concatenate([_pad(a, w), _pad(b, w)])
                        del dp["replicas"]["series"][s]
                        dp["replicas"]["series"].create_dataset(s, data=joined)
                        if s in dp["observables"]:
                            dp["observables"][s][...] = _estimate(joined)
                    dp.attrs["replicas"] = np.int64(dp["replicas"]["replica"].shape[0])
                    dp.attrs["collisions"] = np.uint64(int(dp.attrs["collisions"]) + int(sp.attrs["collisions"]))
        dst["parameters"].attrs["points"] = np.int64(len(index))
    os.replace(tmp, out)
    print(f"fake_kickgas merge: wrote {out} ({len(index)} points from {len(inputs)} files)")
    return 0


def main():
    if len(sys.argv) < 2 or sys.argv[1] not in ("run", "merge"):
        print("usage: fake_kickgas.py run|merge ...", file=sys.stderr)
        return 2
    return run(sys.argv[2:]) if sys.argv[1] == "run" else merge(sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())

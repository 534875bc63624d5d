#!/usr/bin/python3
"""Checks the H5MD particles groups of kickgas result files (docs/output-format.md, "Particles").

    check_particles.py layout FILE INTERVAL [SNAPSHOT_TIMES]   the H5MD 1.1 layout, with h5py
    check_particles.py mdanalysis FILE                         MDAnalysis reads what h5py reads

INTERVAL is --trajectory-interval, SNAPSHOT_TIMES --snapshot-times (comma-separated), both in
Enskog mean free times. Exit status 0 when every check passes, 1 with the failures listed.
"""
import sys

import h5py
import numpy as np

problems = []


def check(ok, what):
    if not ok:
        problems.append(what)
    return ok


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def particle_groups(f):
    return [(name, f["particles"][name]) for name in sorted(f["particles"])]


def check_element(g, where, shape, frames):
    """A time-dependent H5MD element: value [F, ...], step int [F], time float [F]."""
    e = g[where]
    check(isinstance(e, h5py.Group), f"{e.name}: not a group")
    check(e["value"].shape == shape, f"{e.name}/value: shape {e['value'].shape}, expected {shape}")
    check(e["value"].dtype == np.float64, f"{e.name}/value: {e['value'].dtype}, expected float64")
    check(e["step"].shape == (frames,) and e["step"].dtype.kind == "i", f"{e.name}/step: not int [{frames}]")
    check(e["time"].shape == (frames,) and e["time"].dtype == np.float64, f"{e.name}/time: not float64 [{frames}]")
    check("reduced_unit" in e["value"].attrs and "reduced_unit" in e["time"].attrs,
          f"{e.name}: value and time need a reduced_unit attribute")
    # MDAnalysis 2.4 refuses a unit attribute it does not know (sigma is none of its units).
    check("unit" not in e["value"].attrs and "unit" not in e["time"].attrs, f"{e.name}: unexpected unit attribute")
    return e


def layout(path, interval, snapshot_times):
    with h5py.File(path, "r") as f:
        h5md = f["h5md"]
        check(list(h5md.attrs["version"]) == [1, 1], "/h5md@version is not [1, 1]")
        check(text(h5md["author"].attrs["name"]) != "", "/h5md/author@name is empty")
        check(text(h5md["creator"].attrs["name"]) == "kickgas", "/h5md/creator@name is not kickgas")
        check("version" in h5md["creator"].attrs, "/h5md/creator@version missing")
        sample_interval = float(text(f["parameters"].attrs["sample-interval"]))
        expected_groups = set()
        for pname, p in f["points"].items():
            replicas = p["replicas/replica"][()]
            arrays = list(p["replicas/arrays"]) if "arrays" in p["replicas"] else []
            check(not any(a.startswith("frame_") or a.startswith("snapshots_") for a in arrays),
                  f"{p.name}/replicas/arrays holds frames: {arrays}")
            for r in replicas:
                expected_groups.add((f"{pname}_replica_{int(r):04d}", pname))
        names = {n for n, _ in particle_groups(f)}
        check(names == {n for n, _ in expected_groups},
              f"particles groups {sorted(names)}, expected {sorted(n for n, _ in expected_groups)}")
        for name, pname in sorted(expected_groups):
            if name not in names:
                continue
            g = f["particles"][name]
            p = f["points"][pname]
            D, N, L, omega = int(p.attrs["dim"]), int(p.attrs["N"]), float(p.attrs["box_length"]), float(p.attrs["omega_E"])
            check(text(g.attrs["point"]) == "/points/" + pname, f"{g.name}@point is {g.attrs['point']}")
            box = g["box"]
            check(int(box.attrs["dimension"]) == D, f"{box.name}@dimension is not {D}")
            check([text(b) for b in box.attrs["boundary"]] == ["periodic"] * D, f"{box.name}@boundary is not periodic")
            F = g["position/value"].shape[0]
            check(F > 0, f"{g.name}: no frames")
            edges = check_element(box, "edges", (F, D, D), F)["value"][()]
            check(np.array_equal(edges, np.broadcast_to(L * np.eye(D), (F, D, D))), f"{box.name}/edges: not diag(L)")
            pos = check_element(g, "position", (F, N, D), F)
            vel = check_element(g, "velocity", (F, N, D), F)
            x = pos["value"][()]
            check(np.all((x >= 0) & (x < L)), f"{pos.name}/value: positions outside [0, L)")
            check(np.all(np.isfinite(vel["value"][()])), f"{vel.name}/value: not finite")
            t, step = pos["time"][()], pos["step"][()]
            for e in (vel, box["edges"]):
                check(np.array_equal(e["time"][()], t) and np.array_equal(e["step"][()], step),
                      f"{e.name}: step or time differ from position's")
            check(t[0] == 0.0 and step[0] == 0 if interval > 0 else True, f"{pos.name}: first frame not at the start")
            check(np.all(np.diff(t) > 0), f"{pos.name}/time: not increasing")
            check(np.all(np.diff(step) >= 0), f"{pos.name}/step: decreasing")
            # Every requested time up to the last frame is covered by the first frame after it,
            # at most one sample interval later; one frame per requested instant, no more.
            tau = t * omega  # in Enskog mean free times
            due = sorted(set(snapshot_times) | set(np.arange(0.0, tau[-1] + 1e-9, interval) if interval > 0 else []))
            due = [d for d in due if d <= tau[-1] + 1e-9]
            for d in due:
                after = tau[tau >= d - 1e-9]
                check(after.size and after[0] - d <= sample_interval + 1e-9,
                      f"{pos.name}: requested time {d} has no frame within a sample interval")
            check(F <= len(due), f"{pos.name}: {F} frames for {len(due)} requested times")
            mean_free_time_steps = step[-1] / max(tau[-1], 1e-300)  # collisions per mean free time
            check(abs(mean_free_time_steps / (N / 2) - 1) < 0.5,
                  f"{pos.name}/step: {mean_free_time_steps:.3g} collisions per mean free time, expected about N/2")


def mdanalysis(path):
    import warnings
    warnings.simplefilter("ignore")
    import MDAnalysis as mda

    with h5py.File(path, "r") as f:
        name, g = particle_groups(f)[0]
        x, v = g["position/value"][()], g["velocity/value"][()]
        t, step = g["position/time"][()], g["position/step"][()]
        L = g["box/edges/value"][0, 0, 0]
    # No topology in the file: MDAnalysis's minimal topology, N atoms. kickgas's units are reduced
    # (sigma, tau), so no conversion.
    u = mda.Universe(path, format="H5MD", topology_format="MINIMAL", n_atoms=x.shape[1], convert_units=False)
    check(u.trajectory.n_frames == x.shape[0], f"MDAnalysis: {u.trajectory.n_frames} frames, the file {x.shape[0]}")
    for ts in u.trajectory:
        k = ts.frame
        check(np.allclose(ts.positions, x[k], rtol=1e-6, atol=1e-5), f"frame {k}: positions differ")
        check(np.allclose(ts.velocities, v[k], rtol=1e-6, atol=1e-5), f"frame {k}: velocities differ")
        check(np.allclose(ts.dimensions, [L, L, L, 90, 90, 90], rtol=1e-6), f"frame {k}: box {ts.dimensions}")
        check(ts.time == t[k], f"frame {k}: time {ts.time}, the file {t[k]}")
        check(ts.data["step"] == step[k], f"frame {k}: step {ts.data['step']}, the file {step[k]}")
    print(f"MDAnalysis {mda.__version__} read {u.trajectory.n_frames} frames of {u.atoms.n_atoms} atoms from "
          f"/particles/{name}")


def main(argv):
    if len(argv) >= 3 and argv[0] == "layout":
        times = [float(s) for s in argv[3].split(",")] if len(argv) > 3 and argv[3] else []
        layout(argv[1], float(argv[2]), times)
    elif len(argv) == 2 and argv[0] == "mdanalysis":
        mdanalysis(argv[1])
    else:
        print(__doc__, file=sys.stderr)
        return 2
    for p in problems:
        print("check_particles:", p)
    if not problems:
        print(f"check_particles {argv[0]}: ok ({argv[1]})")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

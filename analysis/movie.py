#!/usr/bin/python3
"""Renders a trajectory (an H5MD particles group) as an animation, particles coloured by kinetic energy.

    analysis/movie.py RESULT.h5 --out movie.mp4 [--point 0 --replica 0 | --group NAME]
                      [--first 0 --last -1 --stride 1] [--fps 10] [--dpi 100]
                      [--slab-z Z] [--local R] [--still frame.png --still-frame K]

RESULT.h5 is a kickgas result file with /particles (kickgas run --trajectory-interval X, or
--snapshot-times; docs/output-format.md, "Particles"), or any H5MD 1.1 file with a particles group.
One replica is drawn: its particles group /particles/point_PPP_replica_RRRR (--point, --replica),
or --group NAME, or the first group of the file.

* 2D: every disk at its real size (diameter sigma = 1), in the periodic box, with its periodic
  images where it crosses an edge.
* 3D: the cut through the plane z = Z (--slab-z, default L/2): every sphere that crosses the plane,
  drawn as its circle of intersection.
* Colour: the kinetic energy v^2/2 (m = 1, units T_E), on a log scale shared by all frames
  (1st to 99.9th percentile), with a colour bar. Cold, dense clusters show as dark regions.
  --local R colours each particle by the local kinetic energy instead: the mean v^2/2 of the
  particles in its square cell of side about R and the 8 (3D: 26) cells around it (periodic), which
  averages out the single-particle fluctuations and shows the cold regions as patches.
* Title: alpha, phi, N, the replica, and the time in Enskog mean free times after the production
  start (t omega_E, omega_E from the point's attributes; time units when the file has none).

The output format follows --out: .mp4 through ffmpeg (Debian's ffmpeg package), .gif through
Pillow; .mp4 without ffmpeg falls back to .gif beside it, with a message. --still writes one frame
as PNG as well. Prints the file written. Exit status 0, or 2 on bad input (no particles group,
unknown group, empty frame range).
"""
import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402


class UsageError(Exception):
    pass


def group_name(point, replica):
    """The name kickgas gives the particles group of a replica (docs/output-format.md)."""
    return f"point_{point:03d}_replica_{replica:04d}"


def open_trajectory(f, group=None, point=None, replica=None):
    """The particles group to draw and the metadata for the title: a dict."""
    if "particles" not in f or not len(f["particles"]):
        raise UsageError("no /particles group: run kickgas with --trajectory-interval or --snapshot-times")
    names = sorted(f["particles"])
    if group is None and (point is not None or replica is not None):
        group = group_name(point or 0, replica or 0)
    if group is None:
        group = names[0]
    if group not in f["particles"]:
        raise UsageError(f"no particles group '{group}'; the file has: {', '.join(names)}")
    g = f["particles"][group]
    meta = {"group": group, "replica": g.attrs.get("replica"), "omega_E": None, "alpha": None, "phi": None}
    point_path = g.attrs.get("point")
    if isinstance(point_path, bytes):
        point_path = point_path.decode()
    if point_path and point_path in f:
        pa = f[point_path].attrs
        meta.update(omega_E=float(pa["omega_E"]), alpha=float(pa["alpha"]), phi=float(pa["phi"]))
    return g, meta


def box_side(g, frame):
    """Side of the (cubic) box at a frame: edges as a D x D matrix (kickgas) or a D vector."""
    edges = g["box/edges"]
    value = edges["value"][frame] if isinstance(edges, h5py.Group) else edges[()]
    value = np.asarray(value)
    return float(value[0, 0] if value.ndim == 2 else value[0])


def kinetic_energy(v):
    return 0.5 * np.sum(v * v, axis=-1)


def local_energy(pos, e, L, radius):
    """The mean of e over each particle's cell (side about radius) and its neighbour cells."""
    dim = pos.shape[1]
    m = max(int(L // radius), 1)
    cell = np.minimum((pos / L * m).astype(int), m - 1)
    flat = np.ravel_multi_index(cell.T, (m,) * dim)
    sums = np.bincount(flat, weights=e, minlength=m ** dim).reshape((m,) * dim)
    counts = np.bincount(flat, minlength=m ** dim).reshape((m,) * dim).astype(float)
    total_sum, total_count = np.zeros_like(sums), np.zeros_like(counts)
    for shift in np.ndindex(*(3,) * dim):
        offset = tuple(s - 1 for s in shift) if m >= 3 else tuple(0 for _ in shift)
        total_sum += np.roll(sums, offset, axis=tuple(range(dim)))
        total_count += np.roll(counts, offset, axis=tuple(range(dim)))
    return (total_sum / np.maximum(total_count, 1.0)).ravel()[flat]


def energy_norm(g, frames, colour):
    """A log colour scale shared by the frames drawn: 1st to 99.9th percentile of the colour."""
    sample = frames[:: max(1, len(frames) // 50)]
    e = np.concatenate([colour(k) for k in sample])
    e = e[e > 0]
    lo, hi = (np.percentile(e, 1.0), np.percentile(e, 99.9)) if e.size else (1e-3, 1.0)
    return LogNorm(vmin=lo, vmax=max(hi, lo * 1.01))


def disks_in_view(pos, L, dim, slab_z):
    """Centres (x, y) and diameters of the circles to draw, periodic images included."""
    if dim == 2:
        xy, diam, keep = pos[:, :2], np.ones(len(pos)), np.arange(len(pos))
    else:
        dz = (pos[:, 2] - slab_z + 0.5 * L) % L - 0.5 * L  # nearest image in z
        keep = np.flatnonzero(np.abs(dz) < 0.5)
        xy, diam = pos[keep, :2], np.sqrt(np.maximum(1.0 - 4.0 * dz[keep] ** 2, 0.0))
    centres, diameters, index = [xy], [diam], [keep]
    for sx in (-1, 0, 1):  # images of the circles that cross an edge
        for sy in (-1, 0, 1):
            if sx == 0 and sy == 0:
                continue
            shifted = xy + L * np.array([sx, sy])
            r = 0.5 * diam
            inside = ((shifted[:, 0] + r > 0) & (shifted[:, 0] - r < L) &
                      (shifted[:, 1] + r > 0) & (shifted[:, 1] - r < L))
            centres.append(shifted[inside])
            diameters.append(diam[inside])
            index.append(keep[inside])
    return np.concatenate(centres), np.concatenate(diameters), np.concatenate(index)


class Movie:
    def __init__(self, g, meta, frames, slab_z=None, dpi=100, local=None):
        self.g, self.meta, self.frames, self.local = g, meta, frames, local
        self.dim = int(g["box"].attrs["dimension"])
        self.L = box_side(g, frames[0])
        self.slab_z = 0.5 * self.L if slab_z is None else slab_z
        self.time = g["position/time"][()]
        self.norm = energy_norm(g, frames, self.colour)
        self.fig, self.ax = plt.subplots(figsize=(6.4, 5.6), dpi=dpi, layout="constrained")
        self.ax.set_xlim(0, self.L)
        self.ax.set_ylim(0, self.L)
        self.ax.set_aspect("equal")
        self.ax.set_xlabel("x / sigma")
        self.ax.set_ylabel("y / sigma")
        self.collection = None
        mappable = plt.cm.ScalarMappable(norm=self.norm, cmap="inferno")
        label = "kinetic energy v^2/2 (m = 1, T_E = 1)"
        if local:
            label = f"local kinetic energy: mean v^2/2 over about {local:g} sigma (T_E = 1)"
        self.fig.colorbar(mappable, ax=self.ax, label=label, shrink=0.9)

    def colour(self, frame):
        """The value that colours each particle at a frame."""
        e = kinetic_energy(self.g["velocity/value"][frame])
        if self.local:
            e = local_energy(self.g["position/value"][frame], e, self.L, self.local)
        return e

    def title(self, frame):
        m = self.meta
        head = []
        if m["alpha"] is not None:
            head.append(f"alpha={m['alpha']:g}, phi={m['phi']:g}")
        head.append(f"N={self.g['position/value'].shape[1]}")
        if m["replica"] is not None:
            head.append(f"replica {int(m['replica'])}")
        t = self.time[frame]
        when = f"t = {t * m['omega_E']:.1f} mean free times" if m["omega_E"] else f"t = {t:.3g}"
        cut = f", cut z = {self.slab_z:.3g}" if self.dim == 3 else ""
        return ", ".join(head) + "\n" + when + " after the production start" + cut

    def draw(self, k):
        frame = self.frames[k]
        pos = self.g["position/value"][frame]
        centres, diameters, index = disks_in_view(pos, self.L, self.dim, self.slab_z)
        if self.collection is not None:
            self.collection.remove()
        self.collection = EllipseCollection(diameters, diameters, np.zeros(len(diameters)), units="xy",
                                            offsets=centres, offset_transform=self.ax.transData,
                                            cmap="inferno", norm=self.norm, linewidths=0)
        self.collection.set_array(np.maximum(self.colour(frame)[index], self.norm.vmin))
        self.ax.add_collection(self.collection)
        self.ax.set_title(self.title(frame), fontsize=10)
        return (self.collection,)


def output_path(out):
    """The file to write: .mp4 needs ffmpeg, otherwise a .gif beside it."""
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".mp4", ".gif"):
        raise UsageError(f"--out {out}: the name must end in .mp4 or .gif")
    if ext == ".mp4" and not animation.writers.is_available("ffmpeg"):
        gif = os.path.splitext(out)[0] + ".gif"
        print(f"movie: ffmpeg is not available; writing {gif} instead of {out}", file=sys.stderr)
        return gif
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", help="kickgas result file (or H5MD file) with /particles")
    ap.add_argument("--out", required=True, help="movie.mp4 (ffmpeg) or movie.gif (Pillow)")
    ap.add_argument("--point", type=int, help="point number (kickgas result files); default 0")
    ap.add_argument("--replica", type=int, help="replica number (kickgas result files); default 0")
    ap.add_argument("--group", help="the particles group's name (instead of --point/--replica)")
    ap.add_argument("--first", type=int, default=0, help="first frame (default 0)")
    ap.add_argument("--last", type=int, default=-1, help="last frame, inclusive (default -1: the last)")
    ap.add_argument("--stride", type=int, default=1, help="every this many frames (default 1)")
    ap.add_argument("--fps", type=float, default=10.0, help="frames per second of the movie (default 10)")
    ap.add_argument("--dpi", type=int, default=100, help="resolution (default 100)")
    ap.add_argument("--slab-z", type=float, help="3D: the height of the cut, sigma (default L/2)")
    ap.add_argument("--local", type=float, help="colour by the local kinetic energy over about this many sigma")
    ap.add_argument("--still", help="also write one frame as PNG here")
    ap.add_argument("--still-frame", type=int, default=-1,
                    help="which of the drawn frames --still shows (default -1: the last)")
    args = ap.parse_args(argv)
    try:
        if args.stride < 1:
            raise UsageError(f"--stride {args.stride}: must be >= 1")
        if args.local is not None and not args.local > 0:
            raise UsageError(f"--local {args.local}: must be > 0")
        out = output_path(args.out)
        with h5py.File(args.file, "r") as f:
            g, meta = open_trajectory(f, args.group, args.point, args.replica)
            n = g["position/value"].shape[0]
            last = args.last if args.last >= 0 else n + args.last
            frames = list(range(max(args.first, 0), min(last, n - 1) + 1, args.stride))
            if not frames:
                raise UsageError(f"no frames in --first {args.first} --last {args.last} (the group has {n})")
            movie = Movie(g, meta, frames, args.slab_z, args.dpi, args.local)
            anim = animation.FuncAnimation(movie.fig, movie.draw, frames=len(frames), blit=False)
            writer = (animation.FFMpegWriter(fps=args.fps, bitrate=2400) if out.endswith(".mp4")
                      else animation.PillowWriter(fps=args.fps))
            anim.save(out, writer=writer, dpi=args.dpi)
            print(f"movie: {out} ({len(frames)} frames of {meta['group']})")
            if args.still:
                movie.draw(args.still_frame % len(frames))
                movie.fig.savefig(args.still, dpi=args.dpi)
                print(f"movie: {args.still}")
            plt.close(movie.fig)
    except (UsageError, OSError, KeyError) as e:
        print(f"movie: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

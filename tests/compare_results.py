#!/usr/bin/python3
"""Compares the /points and /particles groups of two kickgas result files bit for bit.

Each point's performance group (wall-clock times, collisions per second, ns per particle-kick,
engine memory: what measures the machine) is skipped; every other dataset and attribute must be
identical.
Exit status 0 when identical, 1 with a list of differences otherwise.
"""
import sys

import h5py
import numpy as np

def skipped(name):
    parts = name.split("/")
    return len(parts) >= 2 and parts[1] == "performance"


def same(a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        if a.dtype.kind == "f":
            return bool(np.array_equal(a, b, equal_nan=True))
        return bool(np.array_equal(a, b))
    return a == b


def main(left, right):
    problems = []
    with h5py.File(left, "r") as fa, h5py.File(right, "r") as fb:
        for top in ("points", "particles"):
            if top == "particles" and top not in fa and top not in fb:  # optional
                continue
            if top not in fa or top not in fb:
                problems.append(f"only in one file: /{top}")
                continue
            names_a, names_b = set(), set()
            fa[top].visit(lambda n: names_a.add(n))
            fb[top].visit(lambda n: names_b.add(n))
            for n in sorted(names_a ^ names_b):
                problems.append(f"only in one file: /{top}/{n}")
            for n in sorted(names_a & names_b):
                if skipped(n):
                    continue
                oa, ob = fa[top][n], fb[top][n]
                for k in set(oa.attrs) | set(ob.attrs):
                    if skipped(k):
                        continue
                    if k not in oa.attrs or k not in ob.attrs or not same(oa.attrs[k], ob.attrs[k]):
                        problems.append(f"attribute differs: /{top}/{n}@{k}")
                if isinstance(oa, h5py.Dataset) and not same(oa[()], ob[()]):
                    problems.append(f"dataset differs: /{top}/{n}")
    for p in problems:
        print(p)
    if not problems:
        print(f"identical: {left} {right} (machine-dependent datasets skipped)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))

#!/usr/bin/python3
"""Converts OBJ shapes (one OBJ per shape, the target's topology) to the raw shape-set format.

  bench/peer/obj_to_raw.py --shapes DIR_or_LIST --out DIR [--rest T.obj] [--method NAME]
      [--units cm|mm|m] [--timings TIMINGS.json] [--exclude GLOBS]

For a method whose output is OBJs (or a ground truth kept as OBJs), so that compare.py can put it
in the table. Only the `v` lines are read, in file order: each OBJ must have the same vertex count
(and the --rest OBJ's, if given). --shapes is a directory (every *.obj except the --rest file and
names matching --exclude), a text file of paths, or a comma-separated list; a shape is named by its
file's stem. --timings is a JSON object copied into index.json "timings" (keys as in
bench/peer/README.md: bind_s or mapping_s, per_shape_mean_s, shapes_s, total_s).
Plain python3 + numpy.
"""

import argparse
import fnmatch
import json
import os
import sys

import numpy as np


def fail(msg):
    print(f"obj_to_raw.py: error: {msg}", file=sys.stderr)
    sys.exit(1)


def read_v(path):
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as f:
            rows = [ln[2:] for ln in f if ln.startswith("v ")]
    except OSError as e:
        fail(f"cannot read '{path}': {e}")
    if not rows:
        fail(f"'{path}' has no 'v' lines")
    ncol = len(rows[0].split())
    flat = np.array(" ".join(rows).split(), dtype=np.float64)
    if ncol < 3 or flat.size != ncol * len(rows):
        fail(f"'{path}': 'v' lines do not all have the same number of values")
    return flat.reshape(len(rows), ncol)[:, :3]


def write_bin(path, arr):
    tmp = os.path.join(os.path.dirname(path), "." + os.path.basename(path) + ".tmp")
    np.ascontiguousarray(arr, dtype="<f4").tofile(tmp)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description="OBJ shapes to the raw shape-set format.")
    ap.add_argument("--shapes", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--rest", default="", help="the target's neutral OBJ (written as rest.f32)")
    ap.add_argument("--method", default="obj")
    ap.add_argument("--units", default=None, choices=("cm", "mm", "m"))
    ap.add_argument("--timings", default="", help="JSON object to store as the timings")
    ap.add_argument("--exclude", default="", help="comma-separated name globs to skip in a dir")
    a = ap.parse_args()

    spec = a.shapes
    if os.path.isdir(spec):
        globs = [g for g in a.exclude.split(",") if g]
        rest_real = os.path.realpath(a.rest) if a.rest else None
        paths = [os.path.join(spec, n) for n in sorted(os.listdir(spec))
                 if n.lower().endswith(".obj")
                 and os.path.realpath(os.path.join(spec, n)) != rest_real
                 and not any(fnmatch.fnmatch(os.path.splitext(n)[0], g) for g in globs)]
    elif os.path.isfile(spec) and not spec.lower().endswith(".obj"):
        with open(spec) as f:
            paths = [ln.strip() for ln in f if ln.strip() and not ln.startswith("#")]
    else:
        paths = [p for p in spec.split(",") if p]
    if not paths:
        fail(f"no OBJ shapes in '{spec}'")
    names = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    if len(set(names)) != len(names):
        fail("two shapes have the same name")

    os.makedirs(a.out, exist_ok=True)
    nv = None
    index = {"format": "facexfer-shapes-v1", "method": a.method, "dtype": "float32",
             "layout": "vertex_count x 3, row-major, little-endian, positions"}
    if a.rest:
        R = read_v(a.rest)
        nv = len(R)
        write_bin(os.path.join(a.out, "rest.f32"), R)
        index["rest"] = "rest.f32"
    shapes = []
    for n, p in zip(names, paths):
        X = read_v(p)
        if nv is None:
            nv = len(X)
        if len(X) != nv:
            fail(f"'{p}' has {len(X)} vertices, expected {nv}")
        write_bin(os.path.join(a.out, n + ".f32"), X)
        shapes.append({"name": n, "file": n + ".f32"})
    index["vertex_count"] = nv
    index["shapes"] = shapes
    if a.units:
        index["units"] = a.units
    if a.timings:
        try:
            with open(a.timings) as f:
                index["timings"] = json.load(f)
        except (OSError, ValueError) as e:
            fail(f"cannot read timings '{a.timings}': {e}")
    tmp = os.path.join(a.out, ".index.json.tmp")
    with open(tmp, "w") as f:
        json.dump(index, f, indent=1)
    os.replace(tmp, os.path.join(a.out, "index.json"))
    print(f"obj_to_raw.py: {len(shapes)} shapes of {nv} vertices -> {a.out}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Error table of one or more transfer methods against a ground truth, in the raw shape-set format.

  bench/peer/compare.py --truth TRUTH_DIR --method NAME=DIR [--method NAME=DIR ...]
      [--vertex-set NAME=FILE ...] [--lip-set NAME] [--jaw-shapes GLOBS] [--shapes a,b,c]
      [--mm-per-unit F] [--label TEXT] [--json OUT.json] [--per-shape]

Folders are in the raw shape-set format of bench/peer/README.md (index.json + rest.f32 +
<shape>.f32). TRUTH_DIR must have `rest` (the target's neutral, T0); each method folder needs the
same vertex count and a file for each compared shape (the shapes compared are the truth's that
every method has, or --shapes). A method folder's `rest`, if present, must equal the truth's (the
same target frame and vertex order) within 1e-4 target units; otherwise the comparison is refused.

Per shape a and method X, with truth T and truth rest T0, over the vertices i of a set (all vertices
unless a vertex set is named):
  e_disp(a) = 100 * sum_i |X_i - T_i| / sum_i |T_i - T0_i|        (%; "no transfer" scores 100)
  mean error = mean_i |X_i - T_i|, max error = max_i |X_i - T_i|   (target units and mm)
Summaries: mean e_disp over the shapes, mean of the per-shape mean errors, max over shapes of the
max error; for the lip set (--lip-set, default "lips" when a set of that name is given) the max
error over every shape and over the jaw-opening shapes (--jaw-shapes, default 'jaw*').
Timings come from the method's index.json "timings" (bind_s, per_shape_mean_s, shapes_s, total_s;
a method without bind, e.g. facexfer, may give "mapping_s" instead, shown in the bind column).
Shapes whose true displacement over a set stays below --min-disp-mm (default 0.1 mm) everywhere are
left out of that set's e_disp (and counted); their mm errors still count.

Vertex-set FILE: JSON, either a list of 0-based vertex indices or {"indices": [...]}.
Prints Markdown on stdout; --json writes everything (per shape too) as JSON.
Plain python3 + numpy.
"""

import argparse
import fnmatch
import json
import os
import sys

import numpy as np

UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}


def fail(msg):
    print(f"compare.py: error: {msg}", file=sys.stderr)
    sys.exit(1)


def load_index(d):
    p = os.path.join(d, "index.json")
    try:
        with open(p) as f:
            idx = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"cannot read '{p}': {e}")
    if idx.get("format") != "facexfer-shapes-v1":
        fail(f"'{p}': format is {idx.get('format')!r}, expected 'facexfer-shapes-v1'")
    if idx.get("dtype", "float32") != "float32":
        fail(f"'{p}': dtype {idx.get('dtype')!r} not supported (float32 only)")
    if not isinstance(idx.get("vertex_count"), int) or idx["vertex_count"] <= 0:
        fail(f"'{p}': vertex_count missing or not a positive integer")
    return idx


def load_positions(d, fname, nv):
    p = os.path.join(d, fname)
    try:
        a = np.fromfile(p, dtype="<f4")
    except OSError as e:
        fail(f"cannot read '{p}': {e}")
    if a.size != nv * 3:
        fail(f"'{p}' holds {a.size} floats, expected {nv} x 3 = {nv * 3}")
    a = a.reshape(nv, 3).astype(np.float64)
    if not np.isfinite(a).all():
        fail(f"'{p}' contains NaN or infinite values")
    return a


def load_set(path, nv):
    try:
        with open(path) as f:
            s = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"cannot read vertex set '{path}': {e}")
    idx = np.asarray(s["indices"] if isinstance(s, dict) else s, dtype=np.int64)
    if idx.ndim != 1 or idx.size == 0:
        fail(f"vertex set '{path}' is empty or not a flat list")
    if idx.min() < 0 or idx.max() >= nv:
        fail(f"vertex set '{path}' has indices outside 0..{nv - 1}")
    return np.unique(idx)


def fmt(x, nd=2):
    if x is None:
        return "-"
    return f"{x:.{nd}f}"


def main():
    ap = argparse.ArgumentParser(description="Error table of transfer methods against a truth.")
    ap.add_argument("--truth", required=True)
    ap.add_argument("--method", action="append", required=True, metavar="NAME=DIR")
    ap.add_argument("--vertex-set", action="append", default=[], metavar="NAME=FILE")
    ap.add_argument("--lip-set", default=None, help="name of the lip vertex set (default 'lips')")
    ap.add_argument("--jaw-shapes", default="jaw*",
                    help="comma-separated globs of the jaw-opening shapes (default 'jaw*')")
    ap.add_argument("--shapes", default="", help="comma-separated subset of shapes")
    ap.add_argument("--mm-per-unit", type=float, default=None,
                    help="millimetres per target unit (default from the truth's 'units', "
                         "cm -> 10; 1 if it has none)")
    ap.add_argument("--min-disp-mm", type=float, default=0.1,
                    help="a shape enters a vertex set's e_disp only if its true displacement "
                         "somewhere in the set reaches this (mm, default 0.1)")
    ap.add_argument("--label", default="", help="title of the table (default: the truth's label)")
    ap.add_argument("--json", default=None, help="write all figures to this JSON file")
    ap.add_argument("--no-transfer", action="store_true",
                    help="add a 'no transfer' row (the target stays neutral: e_disp 100 %%)")
    ap.add_argument("--per-shape", action="store_true", help="also print per-shape tables")
    a = ap.parse_args()

    tidx = load_index(a.truth)
    nv = tidx["vertex_count"]
    if not tidx.get("rest"):
        fail("the truth's index.json names no 'rest' (the target neutral T0)")
    T0 = load_positions(a.truth, tidx["rest"], nv)
    mm = a.mm_per_unit
    if mm is None:
        u = tidx.get("units")
        if u is not None and u not in UNITS_MM:
            fail(f"truth units {u!r} unknown; give --mm-per-unit")
        mm = UNITS_MM.get(u, 1.0)
    units = tidx.get("units", "units")

    sets = {"all": None}
    for spec in a.vertex_set:
        if "=" not in spec:
            fail(f"--vertex-set '{spec}': expected NAME=FILE")
        n, p = spec.split("=", 1)
        sets[n] = load_set(p, nv)
    lip = a.lip_set if a.lip_set is not None else ("lips" if "lips" in sets else None)
    if lip is not None and lip not in sets:
        fail(f"--lip-set '{lip}' is not a given --vertex-set")

    methods = []
    for spec in a.method:
        if "=" not in spec:
            fail(f"--method '{spec}': expected NAME=DIR")
        n, d = spec.split("=", 1)
        idx = load_index(d)
        if idx["vertex_count"] != nv:
            fail(f"method '{n}' has {idx['vertex_count']} vertices, the truth {nv}")
        if idx.get("rest"):
            R = load_positions(d, idx["rest"], nv)
            dev = float(np.abs(R - T0).max())
            if dev > 1e-4:
                fail(f"method '{n}': its rest differs from the truth's by up to {dev:g} "
                     "(another target, frame or vertex order)")
        methods.append((n, d, idx))

    truth_shapes = {s["name"]: s["file"] for s in tidx["shapes"]}
    if a.shapes:
        names = [s for s in a.shapes.split(",") if s]
        miss = [s for s in names if s not in truth_shapes]
        if miss:
            fail(f"shapes not in the truth: {', '.join(miss)}")
    else:
        names = [s["name"] for s in tidx["shapes"]]
    for n, d, idx in methods:
        have = {s["name"] for s in idx["shapes"]}
        if a.shapes:
            miss = [s for s in names if s not in have]
            if miss:
                fail(f"method '{n}' lacks shapes: {', '.join(miss)}")
        else:
            names = [s for s in names if s in have]
    if not names:
        fail("no shape is in both the truth and every method")
    jaw_globs = [g for g in a.jaw_shapes.split(",") if g]
    jaw = [s for s in names if any(fnmatch.fnmatch(s, g) for g in jaw_globs)]

    truth = {s: load_positions(a.truth, truth_shapes[s], nv) for s in names}
    if a.no_transfer:
        methods.append(("no transfer", None, {"method": "no-transfer", "shapes": [], "timings": {}}))
    results = {}
    for n, d, idx in methods:
        files = {s["name"]: s["file"] for s in idx["shapes"]}
        per = {}
        for s in names:
            X = T0 if d is None else load_positions(d, files[s], nv)
            T = truth[s]
            err = np.linalg.norm(X - T, axis=1)
            disp = np.linalg.norm(T - T0, axis=1)
            row = {}
            for sn, sv in sets.items():
                e = err if sv is None else err[sv]
                dd = disp if sv is None else disp[sv]
                den = float(dd.sum())
                # A set the shape barely moves (float noise of the OBJ decimals) would give a
                # ratio of two noises: leave it out of e_disp (its mm errors still count).
                moves = float(dd.max()) * mm >= a.min_disp_mm
                row[sn] = {
                    "e_disp_pct": (100.0 * float(e.sum()) / den) if moves and den > 0 else None,
                    "mean_err": float(e.mean()), "max_err": float(e.max()),
                    "mean_err_mm": float(e.mean()) * mm, "max_err_mm": float(e.max()) * mm,
                    "true_disp_max_mm": float(dd.max()) * mm,
                }
            per[s] = row
        summ = {}
        for sn in sets:
            ed = [per[s][sn]["e_disp_pct"] for s in names if per[s][sn]["e_disp_pct"] is not None]
            summ[sn] = {
                "mean_e_disp_pct": float(np.mean(ed)) if ed else None,
                "shapes_counted": len(ed),
                "shapes_without_displacement": len(names) - len(ed),
                "mean_err_mm": float(np.mean([per[s][sn]["mean_err_mm"] for s in names])),
                "max_err_mm": float(np.max([per[s][sn]["max_err_mm"] for s in names])),
            }
        lipsum = None
        if lip is not None:
            lipsum = {"max_err_mm_all_shapes": summ[lip]["max_err_mm"],
                      "max_err_mm_jaw_shapes": (float(np.max([per[s][lip]["max_err_mm"]
                                                              for s in jaw])) if jaw else None),
                      "jaw_shapes": jaw}
        results[n] = {"dir": os.path.abspath(d) if d else None, "method": idx.get("method"),
                      "method_version": idx.get("method_version"),
                      "timings": idx.get("timings", {}), "per_shape": per, "summary": summ,
                      "lips": lipsum}

    title = a.label or tidx.get("label") or os.path.basename(os.path.abspath(a.truth))
    out = []
    out.append(f"### {title}: {len(names)} shapes, {nv} vertices (errors in mm; "
               f"1 {units} = {mm:g} mm)")
    out.append("")
    hdr = ["method", "mean e_disp %", "mean err mm", "max err mm"]
    for sn in sets:
        if sn != "all":
            hdr += [f"{sn} e_disp %", f"{sn} max mm"]
    if lip is not None:
        hdr += [f"{lip} max mm ({a.jaw_shapes})"]
    hdr += ["bind/map s", "per shape s", f"{len(names)} shapes s", "total s"]
    out.append("| " + " | ".join(hdr) + " |")
    out.append("|" + "---|" * len(hdr))
    for n, r in results.items():
        s = r["summary"]
        t = r["timings"]
        cells = [n, fmt(s["all"]["mean_e_disp_pct"]), fmt(s["all"]["mean_err_mm"], 3),
                 fmt(s["all"]["max_err_mm"], 3)]
        for sn in sets:
            if sn != "all":
                cells += [fmt(s[sn]["mean_e_disp_pct"]), fmt(s[sn]["max_err_mm"], 3)]
        if lip is not None:
            cells += [fmt(r["lips"]["max_err_mm_jaw_shapes"], 3)]
        bind = t.get("bind_s", t.get("mapping_s"))
        per_shape = t.get("per_shape_mean_s")
        # Timings are of the method's own run (maybe of more shapes than compared here).
        cells += [fmt(bind, 3), fmt(per_shape, 4), fmt(t.get("shapes_s"), 3),
                  fmt(t.get("total_s"), 3)]
        out.append("| " + " | ".join(cells) + " |")
    out.append("")
    for n, r in results.items():
        runs = r["timings"].get("runs") or []
        if len(runs) > 1:
            def span(k):
                v = [x[k] for x in runs if x.get(k) is not None]
                return f"{min(v):.3f}-{max(v):.3f}" if v else "-"
            out.append(f"- {n}: {len(runs)} runs in one process (the table shows the last): "
                       f"bind {span('bind_s')} s, per shape {span('per_shape_mean_s')} s, "
                       f"total {span('total_s')} s.")
        for sn, sv in r["summary"].items():
            sk = sv["shapes_without_displacement"]
            if sk:
                out.append(f"- {n}, {sn}: {sk} of {len(names)} shapes move no vertex of the "
                           f"set by {a.min_disp_mm:g} mm; left out of its e_disp.")
    if a.per_shape:
        for n, r in results.items():
            out.append("")
            out.append(f"#### {n}, per shape")
            out.append("")
            h = ["shape", "e_disp %", "mean err mm", "max err mm", "true max disp mm"]
            if lip is not None:
                h += [f"{lip} e_disp %", f"{lip} max mm"]
            h += ["time s"]
            out.append("| " + " | ".join(h) + " |")
            out.append("|" + "---|" * len(h))
            ps_t = r["timings"].get("per_shape_s", {})
            for s in names:
                row = r["per_shape"][s]
                c = [s, fmt(row["all"]["e_disp_pct"]), fmt(row["all"]["mean_err_mm"], 3),
                     fmt(row["all"]["max_err_mm"], 3), fmt(row["all"]["true_disp_max_mm"], 2)]
                if lip is not None:
                    c += [fmt(row[lip]["e_disp_pct"]), fmt(row[lip]["max_err_mm"], 3)]
                c += [fmt(ps_t.get(s), 4)]
                out.append("| " + " | ".join(c) + " |")
    print("\n".join(out))
    if a.json:
        doc = {"truth": os.path.abspath(a.truth), "label": title, "vertex_count": nv,
               "mm_per_unit": mm, "shapes": names, "vertex_sets": list(sets),
               "lip_set": lip, "methods": results}
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=1)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()

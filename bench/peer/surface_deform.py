"""Blender Surface Deform as a peer of `facexfer transfer`: bind once, deform for every shape.

Run inside Blender (3.4, Debian 12 package), headless:

  blender -b --factory-startup --python bench/peer/surface_deform.py -- \
      --source-neutral S.obj --source-shapes DIR_or_LIST --target T.obj --out DIR \
      [--shapes a,b,c] [--falloff 4.0] [--strength 1.0] [--mode positions|keys] \
      [--exclude 'identity*'] [--repeat N]

What it does, in the order a Blender user would do it:
  1. imports the source neutral S and the target T (OBJ, Blender's C++ importer with an identity
     axis conversion, so coordinates are the file's), and checks that each imported mesh has the
     file's vertex count and, vertex by vertex, the file's positions (Blender's importers may split
     or reorder vertices; this refuses to go on if they did);
  2. triangulates both (Surface Deform refuses to bind to concave quads, and ICT FaceKit has two;
     triangulating adds no vertices and keeps their order);
  3. adds a Surface Deform modifier on T aimed at S, binds it ONCE with S at its neutral (timed on
     its own: operator + the evaluation that performs the bind);
  4. for every shape, puts S into that shape (by default by overwriting S's vertex positions, the
     fastest correct way measured here; `--mode keys` uses one shape key per shape instead), lets
     the depsgraph evaluate T, and reads T's deformed vertex positions (timed per shape);
  5. writes DIR in the raw shape-set format of bench/peer/README.md: `rest.f32` (T as imported),
     one `<shape>.f32` per shape (#V x 3 float32 little-endian, T's original vertex order), and
     `index.json` with the vertex count, shape list, and the timings.

Source shapes: a directory (every *.obj in it except the source neutral itself and names matching
--exclude, default `identity*`, ICT FaceKit's identity modes), a text file with one OBJ path per
line, or a comma-separated list of OBJ paths. A shape is named by its file's stem. Every shape must
have the source neutral's vertex count; only its `v` lines are read (the topology is the
neutral's).

Exit status 0 on success, 1 with a message on stderr on any failure (bad input, a vertex-order
mismatch, a bind failure).
"""

import argparse
import fnmatch
import json
import os
import sys
import time

import numpy as np

import bpy


class PeerError(Exception):
    pass


def parse_args(argv):
    # Blender passes its own arguments first; ours come after a lone `--`.
    argv = argv[argv.index("--") + 1:] if "--" in argv else []
    ap = argparse.ArgumentParser(prog="surface_deform.py",
                                 description="Blender Surface Deform transfer of every source "
                                             "shape onto a target; writes raw positions + timings.")
    ap.add_argument("--source-neutral", required=True, help="source neutral OBJ (bind shape)")
    ap.add_argument("--source-shapes", required=True,
                    help="directory of shape OBJs, a text file listing OBJ paths, or a "
                         "comma-separated list of OBJ paths")
    ap.add_argument("--target", required=True, help="target neutral OBJ (the mesh deformed)")
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--shapes", default="", help="comma-separated subset of shape names")
    ap.add_argument("--exclude", default="identity*",
                    help="comma-separated name globs skipped in a shape directory "
                         "(default 'identity*')")
    ap.add_argument("--falloff", type=float, default=4.0,
                    help="Surface Deform interpolation falloff (Blender default 4.0)")
    ap.add_argument("--strength", type=float, default=1.0,
                    help="Surface Deform strength (default 1.0)")
    ap.add_argument("--mode", choices=("positions", "keys"), default="positions",
                    help="how the source takes each shape: overwrite its vertex positions "
                         "(default) or one shape key per shape")
    ap.add_argument("--source-vertices", default="",
                    help="bind to this part of the source only: comma-separated 0-based vertex "
                         "ranges, e.g. 0-11247 (ICT FaceKit face + head and neck); polygons with "
                         "a vertex outside are dropped. Default: the whole source")
    ap.add_argument("--source-landmarks", default="",
                    help="landmarks of the source neutral (JSON: a list of vertex indices, "
                         "{'indices': [...]}, ICT FaceKit's vertex_indices.json, or "
                         "{'positions': [[x,y,z], ...]}); with --target-landmarks, the source "
                         "object is placed on the target by the least-squares similarity "
                         "(rotation, uniform scale, translation) between them before binding, "
                         "as a user would line the two heads up")
    ap.add_argument("--target-landmarks", default="",
                    help="the target's landmarks, same forms and order as --source-landmarks")
    ap.add_argument("--align", choices=("similarity", "similarity-unscaled", "rigid"),
                    default="similarity",
                    help="with landmarks: similarity (default; Blender then scales the source's "
                         "displacements with the head), similarity-unscaled (the same placement, "
                         "and the modifier's strength divided by the scale so displacements keep "
                         "the source's size: Surface Deform's strength is linear in the "
                         "displacement), or rigid (rotation + translation only)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="run the bind and all shapes N times and report every run's timings "
                         "(outputs come from the last); default 1")
    return ap.parse_args(argv)


def read_obj_positions(path):
    """The `v x y z` lines of an OBJ as a #V x 3 float64 array, in file order.

    Only used to check what Blender imported and to read shape OBJs that share the neutral's
    topology; faces, UVs and groups come from Blender's importer.
    """
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as f:
            rows = [line[2:] for line in f if line.startswith("v ")]
    except OSError as e:
        raise PeerError(f"cannot read '{path}': {e}")
    if not rows:
        raise PeerError(f"'{path}' has no 'v' lines")
    # Some OBJs carry vertex colours (v x y z r g b): keep the first three numbers of each row.
    first = rows[0].split()
    ncol = len(first)
    flat = np.array(" ".join(rows).split(), dtype=np.float64)
    if ncol < 3 or flat.size != ncol * len(rows):
        raise PeerError(f"'{path}': 'v' lines do not all have the same number of values")
    return flat.reshape(len(rows), ncol)[:, :3]


def import_obj(path):
    """Imports one OBJ as one mesh object whose vertices are the file's, in the file's order."""
    ref = read_obj_positions(path)
    before = set(bpy.data.objects)
    # forward Y / up Z is Blender's own frame: no axis conversion, coordinates stay the file's.
    bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z", validate_meshes=False)
    new = [o for o in bpy.data.objects if o not in before]
    if len(new) != 1 or new[0].type != "MESH":
        # Several `o` lines give several objects; the legacy importer can keep one object in file
        # vertex order (split_mode OFF).
        for o in new:
            bpy.data.objects.remove(o, do_unlink=True)
        if not hasattr(bpy.ops.import_scene, "obj"):
            bpy.ops.preferences.addon_enable(module="io_scene_obj")
        bpy.ops.import_scene.obj(filepath=path, split_mode="OFF", use_split_objects=False,
                                 use_split_groups=False, use_groups_as_vgroups=False,
                                 use_edges=False, use_smooth_groups=False,
                                 use_image_search=False, axis_forward="Y", axis_up="Z")
        new = [o for o in bpy.data.objects if o not in before]
        if len(new) != 1 or new[0].type != "MESH":
            raise PeerError(f"'{path}' imported as {len(new)} objects, expected one mesh")
    obj = new[0]
    obj.matrix_world.identity()
    me = obj.data
    nv = len(me.vertices)
    if nv != len(ref):
        raise PeerError(f"'{path}': Blender imported {nv} vertices, the file has {len(ref)}: "
                        "vertex order cannot be kept")
    co = np.empty(nv * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    dev = float(np.abs(co.reshape(-1, 3).astype(np.float64) - ref).max())
    # float32 rounding of the file's decimals; anything larger means reordered or moved vertices.
    tol = 1e-6 * max(1.0, float(np.abs(ref).max())) * 8
    if dev > tol:
        raise PeerError(f"'{path}': imported positions differ from the file's by up to {dev:g} "
                        f"(> {tol:g}): vertices were reordered or transformed")
    return obj, ref, dev


def triangulate(obj):
    import bmesh
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    nv = len(bm.verts)
    bmesh.ops.triangulate(bm, faces=bm.faces[:], quad_method="BEAUTY", ngon_method="BEAUTY")
    if len(bm.verts) != nv:
        raise PeerError("triangulation changed the vertex count")
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()


def parse_ranges(spec, n):
    keep = np.zeros(n, dtype=bool)
    for part in spec.split(","):
        part = part.strip()
        if not part:
            continue
        lo, _, hi = part.partition("-")
        try:
            lo = int(lo)
            hi = int(hi) if hi else lo
        except ValueError:
            raise PeerError(f"--source-vertices: '{part}' is not a range like 0-11247")
        if lo < 0 or hi >= n or lo > hi:
            raise PeerError(f"--source-vertices: range {part} outside 0..{n - 1}")
        keep[lo:hi + 1] = True
    if not keep.any():
        raise PeerError("--source-vertices selects no vertex")
    return keep


def keep_vertices(obj, keep, ref):
    """Deletes the source vertices outside `keep`; the rest keep their relative order."""
    import bmesh
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.verts.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[v for v, k in zip(bm.verts, keep) if not k], context="VERTS")
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()
    me = obj.data
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    if len(me.vertices) != int(keep.sum()) or \
            np.abs(co.reshape(-1, 3) - ref[keep].astype(np.float32)).max() > 0:
        raise PeerError("deleting source vertices reordered the rest")
    return len(me.polygons)


def load_landmarks(path, ref, obj=None):
    """Landmark positions (#L x 3) from one of the JSON forms --source-landmarks accepts.

    facexfer's own sidecar ("format": "facexfer-landmarks": entries {"vertex": i} or
    {"triangle": t, "bary": [a, b, c]}) needs the imported object `obj`: triangle t is its
    polygon t, which holds for a triangle mesh (facexfer numbers the triangles of a fan-split
    n-gon, Blender the polygons, so an n-gon mesh needs "positions" instead).
    """
    try:
        with open(path) as f:
            d = json.load(f)
    except (OSError, ValueError) as e:
        raise PeerError(f"cannot read landmarks '{path}': {e}")
    if isinstance(d, dict) and d.get("format") == "facexfer-landmarks":
        out = []
        polys = obj.data.polygons if obj is not None else None
        for k, e in enumerate(d.get("landmarks", [])):
            if "vertex" in e:
                out.append(ref[int(e["vertex"])])
                continue
            t = int(e.get("triangle", -1))
            if polys is None or t < 0 or t >= len(polys) or len(polys[t].vertices) != 3:
                raise PeerError(f"'{path}': landmark {k} is on triangle {t}, which is not a triangle of the "
                                "imported mesh (give the landmarks as positions)")
            b = np.asarray(e["bary"], dtype=np.float64)
            out.append(sum(b[i] * ref[polys[t].vertices[i]] for i in range(3)))
        return np.asarray(out)
    if isinstance(d, dict) and "positions" in d:
        pos = np.asarray(d["positions"], dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise PeerError(f"'{path}': 'positions' is not a list of [x, y, z]")
        return pos
    if isinstance(d, dict):
        d = d.get("indices", d.get("idx_to_landmark_verts"))
    idx = np.asarray(d, dtype=np.int64)
    if idx.ndim != 1 or idx.size < 3 or idx.min() < 0 or idx.max() >= len(ref):
        raise PeerError(f"'{path}': not a list of at least 3 vertex indices in 0..{len(ref) - 1}")
    return ref[idx]


def similarity(src, dst, with_scale=True):
    """Umeyama: s, R, t minimising sum |s R src_i + t - dst_i|^2 (proper rotation; s = 1 when
    not with_scale)."""
    if src.shape != dst.shape:
        raise PeerError(f"source has {len(src)} landmarks, target {len(dst)}")
    ms, md = src.mean(0), dst.mean(0)
    a, b = src - ms, dst - md
    u, sig, vt = np.linalg.svd(b.T @ a / len(src))
    d = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[2] = -1.0
    R = u @ np.diag(d) @ vt
    s = float((sig * d).sum() / (a ** 2).sum() * len(src)) if with_scale else 1.0
    t = md - s * R @ ms
    return s, R, t


def list_shapes(spec, neutral_path, exclude, subset):
    paths = []
    if os.path.isdir(spec):
        globs = [g for g in exclude.split(",") if g]
        neutral_real = os.path.realpath(neutral_path)
        for name in sorted(os.listdir(spec)):
            p = os.path.join(spec, name)
            stem, ext = os.path.splitext(name)
            if ext.lower() != ".obj" or os.path.realpath(p) == neutral_real:
                continue
            if any(fnmatch.fnmatch(stem, g) for g in globs):
                continue
            paths.append(p)
    elif os.path.isfile(spec) and not spec.lower().endswith(".obj"):
        with open(spec) as f:
            paths = [ln.strip() for ln in f if ln.strip() and not ln.startswith("#")]
    else:
        paths = [p for p in spec.split(",") if p]
    shapes = [(os.path.splitext(os.path.basename(p))[0], p) for p in paths]
    names = [n for n, _ in shapes]
    if len(set(names)) != len(names):
        raise PeerError("two source shapes have the same name")
    if subset:
        want = [s for s in subset.split(",") if s]
        missing = [s for s in want if s not in names]
        if missing:
            raise PeerError(f"--shapes names not among the source shapes: {', '.join(missing)}")
        lookup = dict(shapes)
        shapes = [(n, lookup[n]) for n in want]
    if not shapes:
        raise PeerError(f"no source shapes found in '{spec}'")
    return shapes


def evaluated_positions(obj, depsgraph, out):
    ev = obj.evaluated_get(depsgraph)
    me = ev.data  # the evaluated mesh, modifiers applied
    if len(me.vertices) * 3 != out.size:
        raise PeerError(f"evaluated target has {len(me.vertices)} vertices, expected "
                        f"{out.size // 3}")
    me.vertices.foreach_get("co", out)
    return out


def run_once(src, tgt, shapes_pos, args, nv_t):
    """Binds and deforms for every shape; returns (timings, list of #V x 3 float32 outputs)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    src_me = src.data
    neutral_flat = shapes_pos["__neutral__"]

    # The source must be at its neutral when binding.
    if args.mode == "positions":
        src_me.vertices.foreach_set("co", neutral_flat)
        src_me.update()
    else:
        for kb in src_me.shape_keys.key_blocks[1:]:
            kb.value = 0.0
    for m in list(tgt.modifiers):
        tgt.modifiers.remove(m)
    depsgraph.update()

    mod = tgt.modifiers.new(name="SurfaceDeform", type="SURFACE_DEFORM")
    mod.target = src
    mod.falloff = args.falloff
    mod.strength = args.strength

    bpy.context.view_layer.objects.active = tgt
    t0 = time.perf_counter()
    with bpy.context.temp_override(object=tgt, active_object=tgt):
        res = bpy.ops.object.surfacedeform_bind(modifier=mod.name)
    depsgraph.update()  # the bind itself happens in this evaluation
    ev = tgt.evaluated_get(depsgraph)
    _ = len(ev.data.vertices)
    t_bind = time.perf_counter() - t0
    if "FINISHED" not in res or not mod.is_bound:
        raise PeerError("Surface Deform did not bind (see Blender's messages above: concave or "
                        "invalid polygons in the source, or target vertices with no polygon "
                        "in reach)")

    rest_eval = np.empty(nv_t * 3, dtype=np.float32)
    evaluated_positions(tgt, depsgraph, rest_eval)

    per_shape = []
    outs = []
    prev_key = None
    t_all = time.perf_counter()
    for name, _ in args.shape_list:
        out = np.empty(nv_t * 3, dtype=np.float32)
        t1 = time.perf_counter()
        if args.mode == "positions":
            src_me.vertices.foreach_set("co", shapes_pos[name])
            src_me.update()
        else:
            if prev_key is not None:
                prev_key.value = 0.0
            prev_key = src_me.shape_keys.key_blocks[name]
            prev_key.value = 1.0
        depsgraph.update()
        evaluated_positions(tgt, depsgraph, out)
        per_shape.append(time.perf_counter() - t1)
        outs.append(out)
    t_shapes = time.perf_counter() - t_all
    if prev_key is not None:
        prev_key.value = 0.0
    timings = {
        "bind_s": t_bind,
        "shapes_s": t_shapes,
        "per_shape_s": dict(zip([n for n, _ in args.shape_list], per_shape)),
        "per_shape_mean_s": float(np.mean(per_shape)),
        "per_shape_median_s": float(np.median(per_shape)),
        "total_s": t_bind + t_shapes,
    }
    return timings, outs, rest_eval


def main():
    args = parse_args(sys.argv)
    t_start = time.perf_counter()
    os.makedirs(args.out, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)

    t0 = time.perf_counter()
    src, src_ref, src_dev = import_obj(args.source_neutral)
    src.name = "fx_source"
    tgt, tgt_ref, tgt_dev = import_obj(args.target)
    tgt.name = "fx_target"
    t_import = time.perf_counter() - t0

    align = None
    if bool(args.source_landmarks) != bool(args.target_landmarks):
        raise PeerError("--source-landmarks and --target-landmarks go together")
    if args.source_landmarks:
        import mathutils
        ls = load_landmarks(args.source_landmarks, src_ref)
        lt = load_landmarks(args.target_landmarks, tgt_ref, tgt)
        sc, R, tr = similarity(ls, lt, with_scale=(args.align != "rigid"))
        if args.align == "similarity-unscaled":
            args.strength /= sc
        resid = np.linalg.norm(sc * ls @ R.T + tr - lt, axis=1)
        m = np.eye(4)
        m[:3, :3] = sc * R
        m[:3, 3] = tr
        src.matrix_world = mathutils.Matrix(m.tolist())
        align = {"kind": args.align, "scale": sc, "rotation": R.tolist(), "translation": tr.tolist(),
                 "landmarks": len(ls), "residual_mean": float(resid.mean()),
                 "residual_max": float(resid.max()),
                 "landmark_offset_before_mean": float(np.linalg.norm(ls - lt, axis=1).mean())}
        print(f"[surface_deform] source placed on the target by a {args.align} map from {len(ls)} "
              f"landmarks: scale {sc:.4f}, landmark offset {align['landmark_offset_before_mean']:.4g}"
              f" -> {resid.mean():.4g} (mean); modifier strength {args.strength:.4f}",
              file=sys.stderr)

    keep = None
    if args.source_vertices:
        keep = parse_ranges(args.source_vertices, len(src_ref))
        npoly = keep_vertices(src, keep, src_ref)
        print(f"[surface_deform] source cut to {int(keep.sum())} vertices, {npoly} polygons "
              f"({args.source_vertices})", file=sys.stderr)
    t0 = time.perf_counter()
    triangulate(src)
    triangulate(tgt)
    t_tri = time.perf_counter() - t0

    nv_s = len(src.data.vertices)
    nv_t = len(tgt.data.vertices)
    t0 = time.perf_counter()
    args.shape_list = list_shapes(args.source_shapes, args.source_neutral, args.exclude,
                                  args.shapes)
    nv_file = len(src_ref)
    sel = (lambda p: p) if keep is None else (lambda p: p[keep])
    shapes_pos = {"__neutral__": sel(src_ref).astype(np.float32).ravel()}
    for name, path in args.shape_list:
        p = read_obj_positions(path)
        if len(p) != nv_file:
            raise PeerError(f"shape '{name}' ({path}) has {len(p)} vertices, the source "
                            f"neutral {nv_file}")
        shapes_pos[name] = sel(p).astype(np.float32).ravel()
    if args.mode == "keys":
        basis = src.shape_key_add(name="Basis", from_mix=False)
        for name, _ in args.shape_list:
            kb = src.shape_key_add(name=name, from_mix=False)
            kb.data.foreach_set("co", shapes_pos[name])
            kb.value = 0.0
        del basis
    t_load = time.perf_counter() - t0
    print(f"[surface_deform] source {nv_s} vertices, target {nv_t} vertices, "
          f"{len(args.shape_list)} shapes; import {t_import:.3f} s, triangulate {t_tri:.3f} s, "
          f"read shapes {t_load:.3f} s", file=sys.stderr)

    runs = []
    for r in range(max(1, args.repeat)):
        timings, outs, rest_eval = run_once(src, tgt, shapes_pos, args, nv_t)
        runs.append(timings)
        print(f"[surface_deform] run {r + 1}: bind {timings['bind_s']:.3f} s, "
              f"{len(outs)} shapes {timings['shapes_s']:.3f} s "
              f"(mean {timings['per_shape_mean_s']:.4f} s/shape), "
              f"total {timings['total_s']:.3f} s", file=sys.stderr)

    rest_dev = float(np.abs(rest_eval.reshape(-1, 3).astype(np.float64) - tgt_ref).max())

    # Write atomically: each file through a temporary name in the same folder.
    def write_bin(name, arr):
        tmp = os.path.join(args.out, f".{name}.tmp")
        np.ascontiguousarray(arr, dtype="<f4").tofile(tmp)
        os.replace(tmp, os.path.join(args.out, name))

    write_bin("rest.f32", tgt_ref.astype(np.float32))
    shapes_index = []
    for (name, _), out in zip(args.shape_list, outs):
        fname = f"{name}.f32"
        write_bin(fname, out)
        shapes_index.append({"name": name, "file": fname})
    last = runs[-1]
    index = {
        "format": "facexfer-shapes-v1",
        "method": "blender-surface-deform",
        "method_version": f"Blender {bpy.app.version_string}",
        "vertex_count": nv_t,
        "dtype": "float32",
        "layout": "vertex_count x 3, row-major, little-endian, positions",
        "rest": "rest.f32",
        "shapes": shapes_index,
        "source_neutral": os.path.abspath(args.source_neutral),
        "target": os.path.abspath(args.target),
        "params": {"falloff": args.falloff, "strength": args.strength, "mode": args.mode,
                   "source_vertices": args.source_vertices or "all",
                   "source_alignment": align or "none (both as in their files)",
                   "triangulated": "source and target (bmesh BEAUTY)",
                   "threads": bpy.context.scene.render.threads},
        "checks": {"source_import_max_dev": src_dev, "target_import_max_dev": tgt_dev,
                   "rest_after_bind_max_dev": rest_dev},
        "timings": {
            "bind_s": last["bind_s"],
            "shapes_s": last["shapes_s"],
            "per_shape_mean_s": last["per_shape_mean_s"],
            "per_shape_median_s": last["per_shape_median_s"],
            "total_s": last["total_s"],
            "per_shape_s": last["per_shape_s"],
            "runs": [{k: v for k, v in r.items() if k != "per_shape_s"} for r in runs],
            "import_s": t_import, "triangulate_s": t_tri, "read_shapes_s": t_load,
            "wall_s": time.perf_counter() - t_start,
            "note": "bind_s = bind operator + the evaluation that binds; per shape = set the "
                    "source's shape + depsgraph update + read the deformed target; total_s = "
                    "bind_s + shapes_s. Import, triangulation and reading shape files excluded.",
        },
    }
    tmp = os.path.join(args.out, ".index.json.tmp")
    with open(tmp, "w") as f:
        json.dump(index, f, indent=1)
    os.replace(tmp, os.path.join(args.out, "index.json"))
    print(f"[surface_deform] rest after bind deviates from the target by {rest_dev:.3g}; "
          f"wrote {len(outs)} shapes to {args.out}", file=sys.stderr)


if __name__ == "__main__":
    try:
        main()
    except PeerError as e:
        print(f"surface_deform.py: error: {e}", file=sys.stderr)
        sys.stderr.flush()
        os._exit(1)
    except SystemExit as e:  # argparse --help / usage errors
        sys.stderr.flush()
        os._exit(e.code if isinstance(e.code, int) else 1)
    except Exception:
        import traceback
        traceback.print_exc()
        sys.stderr.flush()
        os._exit(1)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)

#!/usr/bin/python3
"""Makes a same-topology target person from ICT FaceKit and its ground-truth expressions.

  bench/peer/make_target.py --ict ../shared/data/ict-facekit --weights 2,-2,2,-2,2 \
      --out-obj /tmp/person.obj --truth /tmp/person_truth [--shapes a,b,c] [--lips-radius 0.6]

person = neutral + sum_k w_k (identityNNN - neutral), k = 000..004 (one weight per mode given;
`--weights 0` gives the ICT neutral itself). The person keeps the ICT topology: its OBJ is the
neutral's file with only the `v` lines replaced (UVs, faces, groups untouched), written with six
decimals, and its ground truth for expression a is  person + (a - neutral),  the ICT deltas added
unchanged. That is an approximation of the truth the real `facexfer evaluate` uses (which also
remeshes the person and samples the expressions barycentrically): label results on it "same
topology person".

Writes:
  --out-obj      the person's neutral OBJ (omitted with --weights 0: use the ICT neutral itself);
  --truth DIR    the ground truth in the raw shape-set format (bench/peer/README.md): rest.f32 (the
                 person, exactly as written to the OBJ), <shape>.f32 per expression, index.json;
  DIR/lips.json  vertex set: face-part vertices (0-9408) within --lips-radius (cm, default 0.6) of
                 any of the 20 lip landmarks (68-point indices 48-67 of vertex_indices.json);
  DIR/face.json  vertex set: the face part, vertices 0-9408 (the upstream README's range).
Prints the person's offset from the ICT neutral (mean and max, mm) over all vertices and the face.
Plain python3 + numpy (Debian's python3-numpy).
"""

import argparse
import json
import os
import re
import sys

import numpy as np

FACE_LAST = 9408  # ICT FaceKit: face part is vertices 0-9408 (upstream README)
MM_PER_CM = 10.0


def read_v(path):
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        rows = [ln[2:] for ln in f if ln.startswith("v ")]
    if not rows:
        sys.exit(f"make_target.py: '{path}' has no 'v' lines")
    return np.array(" ".join(rows).split(), dtype=np.float64).reshape(len(rows), -1)[:, :3]


def write_bin(path, arr):
    tmp = os.path.join(os.path.dirname(path) or ".", "." + os.path.basename(path) + ".tmp")
    np.ascontiguousarray(arr, dtype="<f4").tofile(tmp)
    os.replace(tmp, path)


def write_json(path, obj):
    tmp = os.path.join(os.path.dirname(path) or ".", "." + os.path.basename(path) + ".tmp")
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ict", required=True, help="ICT FaceKit folder")
    ap.add_argument("--weights", required=True,
                    help="comma-separated weights of identity000, identity001, ...")
    ap.add_argument("--out-obj", help="person neutral OBJ to write (needed unless all weights 0)")
    ap.add_argument("--truth", required=True, help="ground-truth folder to write")
    ap.add_argument("--shapes", default="", help="comma-separated subset of expressions")
    ap.add_argument("--lips-radius", type=float, default=0.6,
                    help="lip vertex set radius around the lip landmarks, cm (default 0.6)")
    a = ap.parse_args()

    w = [float(x) for x in a.weights.split(",") if x.strip()]
    neutral_path = os.path.join(a.ict, "generic_neutral_mesh.obj")
    N = read_v(neutral_path)
    P = N.copy()
    for k, wk in enumerate(w):
        if wk != 0.0:
            Ik = read_v(os.path.join(a.ict, f"identity{k:03d}.obj"))
            if Ik.shape != N.shape:
                sys.exit(f"make_target.py: identity{k:03d}.obj has {len(Ik)} vertices, "
                         f"the neutral {len(N)}")
            P += wk * (Ik - N)
    is_self = all(wk == 0.0 for wk in w)

    if not is_self:
        if not a.out_obj:
            sys.exit("make_target.py: --out-obj is required when a weight is not 0")
        # Round to what the OBJ holds, so the truth's rest is the target file exactly.
        P = np.round(P, 6)
        os.makedirs(os.path.dirname(os.path.abspath(a.out_obj)), exist_ok=True)
        tmp = a.out_obj + ".tmp"
        i = 0
        with open(neutral_path, "r", encoding="utf-8", errors="replace") as fin, \
                open(tmp, "w") as fout:
            for ln in fin:
                if ln.startswith("v "):
                    x, y, z = P[i]
                    extra = ln.split()[4:]  # vertex colours, if any, stay
                    fout.write(f"v {x:.6f} {y:.6f} {z:.6f}"
                               + ("".join(" " + e for e in extra)) + "\n")
                    i += 1
                elif ln.startswith("mtllib"):
                    continue  # the material file stays beside the ICT neutral
                else:
                    fout.write(ln)
        os.replace(tmp, a.out_obj)

    names = sorted(os.path.splitext(n)[0] for n in os.listdir(a.ict)
                   if n.endswith(".obj") and n != "generic_neutral_mesh.obj"
                   and not re.match(r"identity\d+\.obj$", n))
    if a.shapes:
        want = [s for s in a.shapes.split(",") if s]
        missing = [s for s in want if s not in names]
        if missing:
            sys.exit(f"make_target.py: unknown expressions: {', '.join(missing)}")
        names = want

    os.makedirs(a.truth, exist_ok=True)
    write_bin(os.path.join(a.truth, "rest.f32"), P)
    shapes = []
    for n in names:
        E = read_v(os.path.join(a.ict, n + ".obj"))
        write_bin(os.path.join(a.truth, n + ".f32"), P + (E - N))
        shapes.append({"name": n, "file": n + ".f32"})

    lm = json.load(open(os.path.join(a.ict, "vertex_indices.json")))["idx_to_landmark_verts"]
    lip_lm = np.array(lm[48:68])
    face = np.arange(FACE_LAST + 1)
    d = np.linalg.norm(N[face][:, None, :] - N[lip_lm][None, :, :], axis=2).min(axis=1)
    lips = face[d <= a.lips_radius]
    write_json(os.path.join(a.truth, "lips.json"),
               {"name": "lips", "indices": lips.tolist(),
                "definition": f"ICT face-part vertices within {a.lips_radius} cm of a lip "
                              "landmark (68-point 48-67)"})
    write_json(os.path.join(a.truth, "face.json"),
               {"name": "face", "indices": face.tolist(),
                "definition": "ICT face part, vertices 0-9408"})

    off = np.linalg.norm(P - N, axis=1) * MM_PER_CM
    label = "ICT neutral (self)" if is_self else "same topology person"
    write_json(os.path.join(a.truth, "index.json"), {
        "format": "facexfer-shapes-v1",
        "method": "ground-truth",
        "label": label,
        "vertex_count": int(len(P)),
        "dtype": "float32",
        "layout": "vertex_count x 3, row-major, little-endian, positions",
        "units": "cm",
        "rest": "rest.f32",
        "shapes": shapes,
        "target": os.path.abspath(neutral_path if is_self else a.out_obj),
        "identity_weights": w,
        "offset_from_ict_mm": {"mean_all": float(off.mean()), "max_all": float(off.max()),
                               "mean_face": float(off[face].mean()),
                               "max_face": float(off[face].max())},
        "note": "truth(a) = person + (ICT a - ICT neutral); same topology as ICT, not remeshed",
    })
    print(f"{label}: {len(P)} vertices, {len(names)} expressions, lips {len(lips)} vertices; "
          f"offset from the ICT neutral: mean {off.mean():.2f} mm (face {off[face].mean():.2f}), "
          f"max {off.max():.2f} mm (face {off[face].max():.2f})")


if __name__ == "__main__":
    main()

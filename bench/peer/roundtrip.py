#!/usr/bin/python3
"""How much of the double transfer (facexfer evaluate --protocol double) is the round trip of the
two mappings alone: ICT FaceKit -> target -> ICT FaceKit with the carry reduced to barycentric
interpolation (no displacement frame, no lid fit, no tear fill, no landmark vertices).

  bench/peer/roundtrip.py TARGET.obj TARGET.landmarks.json [--facexfer build/facexfer]
                          [--source ../shared/data/ict-facekit]

Builds both mappings with `facexfer map` (ICT FaceKit onto the target, the target onto ICT
FaceKit), then, over ICT FaceKit's face part (vertices 0-9408):
  - the round-trip drift: each ICT vertex carried to its place on the target by the backward
    mapping, and from there back onto ICT by the forward mapping (interpolated over the target
    triangle it landed on), against where it started: mean, median, p90 in mm; the vertices that
    land on a triangle at the target's boundary (outside a face-only target) apart;
  - per paper expression, the e_disp of that pure carried round trip (the double transfer's
    e_disp with nothing but the two mappings), and the share of it from boundary vertices.
numpy only. Session 7, person-40k-face (an `evaluate --export` target): drift mean 2.82 /
median 1.01 / p90 7.68 mm; pure round trip e_disp 12.5 % over the seven (surprise 14.1, kiss 10.7,
smile 7.4, sing 21.0) against the double transfer's 13.6 % (13.8 / 13.4 / 8.0 / 22.8). Lee
Perry-Smith: 1.87 / 1.08 / 4.43 mm; 5.5 % (4.4-6.8) against 6.6 %. The double transfer is mostly the two mappings' disagreement: each
direction's closest-point projection slides along its own surface (the thin plates alone come
back within 0.9 mm on average).
"""
import argparse
import os
import struct
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from correspondence import read_obj  # noqa: E402

FACE_END = 9409  # ICT FaceKit's face part: vertices 0-9408

EXPRESSIONS = {  # DESIGN.md §5 (weights 1 unless given)
    'surprise': [('browInnerUp_L', 1), ('browInnerUp_R', 1), ('browOuterUp_L', 1), ('browOuterUp_R', 1),
                 ('eyeWide_L', 1), ('eyeWide_R', 1), ('jawOpen', .5)],
    'kiss': [('mouthPucker', 1)],
    'pain': [('browDown_L', 1), ('browDown_R', 1), ('eyeSquint_L', 1), ('eyeSquint_R', 1), ('noseSneer_L', 1),
             ('noseSneer_R', 1), ('mouthStretch_L', .6), ('mouthStretch_R', .6)],
    'angry': [('browDown_L', 1), ('browDown_R', 1), ('noseSneer_L', .5), ('noseSneer_R', .5), ('mouthPress_L', 1),
              ('mouthPress_R', 1)],
    'sing': [('jawOpen', .6), ('mouthFunnel', .6)],
    'smile': [('mouthSmile_L', 1), ('mouthSmile_R', 1), ('cheekSquint_L', .5), ('cheekSquint_R', .5)],
    'sad': [('browInnerUp_L', 1), ('browInnerUp_R', 1), ('mouthFrown_L', 1), ('mouthFrown_R', 1),
            ('mouthShrugLower', .3)],
}


def read_mapping(path):
    """The per-vertex arrays of a facexfer mapping file (host/mapping/mapping_io.cpp, version 1)."""
    b = open(path, 'rb').read()
    if b[:5] != b'FXMAP':
        sys.exit(path + ': not a facexfer mapping file')
    o = 8 + 8
    _, _, ntv, _, _ = struct.unpack_from('<qqqQQ', b, o)
    o += 40 + 8
    region = np.frombuffer(b, np.int32, ntv, o)
    o += 4 * ntv
    tri = np.frombuffer(b, np.int32, ntv, o)
    o += 4 * ntv
    bary = np.frombuffer(b, np.float32, ntv * 3, o).reshape(ntv, 3).astype(np.float64)
    return region, tri, bary


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('target')
    ap.add_argument('landmarks')
    ap.add_argument('--facexfer', default=os.path.join(here, '../../build/facexfer'))
    ap.add_argument('--source', default=os.path.join(here, '../../../shared/data/ict-facekit'))
    o = ap.parse_args()
    S, SF = read_obj(os.path.join(o.source, 'generic_neutral_mesh.obj'))
    T, TF = read_obj(o.target)
    with tempfile.TemporaryDirectory() as tmp:
        fwd, bwd = os.path.join(tmp, 'fwd.map'), os.path.join(tmp, 'bwd.map')
        for args in ([o.source, o.target, '--target-landmarks', o.landmarks, '-o', fwd],
                     [o.target, o.source, '--source-landmarks', o.landmarks, '-o', bwd]):
            subprocess.run([o.facexfer, 'map'] + args, check=True, stdout=subprocess.DEVNULL)
        _, ftri, fbary = read_mapping(fwd)
        _, btri, bbary = read_mapping(bwd)
    n = FACE_END
    corners = TF[btri[:n]]  # the target triangle each ICT face vertex lands on

    def round_trip(field):  # a per-ICT-vertex field carried to the target and back
        on_target = np.einsum('nk,nkd->nd', fbary, field[SF[ftri]])
        return np.einsum('nk,nkd->nd', bbary[:n], on_target[corners])

    drift = np.linalg.norm(round_trip(S) - S[:n], axis=1) * 10
    edges = np.sort(np.concatenate([TF[:, [0, 1]], TF[:, [1, 2]], TF[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(edges, axis=0, return_counts=True)
    on_boundary = np.zeros(len(T), bool)
    on_boundary[np.unique(uniq[count == 1])] = True
    edge = on_boundary[corners].any(axis=1)
    print('round-trip drift over %d ICT face vertices: mean %.2f, median %.2f, p90 %.2f mm' %
          (n, drift.mean(), np.median(drift), np.percentile(drift, 90)))
    if edge.any():
        print('  %d land on a triangle at the target\'s boundary (mean %.2f mm); the others mean %.2f, median %.2f mm'
              % (edge.sum(), drift[edge].mean(), drift[~edge].mean(), np.median(drift[~edge])))
    print('\n| expression | pure round trip e_disp % | of it, boundary vertices |\n|---|---|---|')
    for name, parts in EXPRESSIONS.items():
        D = sum(w * (read_obj(os.path.join(o.source, s + '.obj'))[0] - S) for s, w in parts)
        err = np.linalg.norm(round_trip(D) - D[:n], axis=1)
        den = np.linalg.norm(D[:n], axis=1).sum()
        print('| %s | %.2f | %.2f |' % (name, 100 * err.sum() / den, 100 * err[edge].sum() / den))


if __name__ == '__main__':
    main()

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

With --truth DIR/truth/correspondence.f32 (an `evaluate --export` target, whose truth that is),
also the same round trip through the true correspondence both ways, as `evaluate --protocol
double` runs it in its last row: each target vertex at its true place on ICT, and back each ICT
vertex that the target's surface covers (the nearest true image of a target triangle within 0.1
of its longest edge, mapping::invert_truth) at its place there, the backward mapping elsewhere;
and for both, the share of the error within 8 mm of a lip landmark. Needs scipy then. Session 12,
person-40k-face: the truth's pure round trip 13.5 % over the seven (sing 24.4 %), 71-86 % of it
within 8 mm of the lips on surprise, kiss and sing, where the person has one row of vertices for
both lips: on the way back its barycentrics mix the lips; the mapping's 9.7 %, 43-65 % there.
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
    ap.add_argument('--truth', help='the target\'s truth/correspondence.f32 (an evaluate --export target)')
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
    truth_trip = None
    if o.truth:
        truth = np.fromfile(o.truth, np.float32).reshape(-1, 3).astype(np.float64)
        if len(truth) != len(T):
            sys.exit('%s: %d places for %d target vertices' % (o.truth, len(truth), len(T)))
        truth_trip = truth_round_trip(S, SF, T, TF, truth, corners, bbary[:n])
    import json
    lm = S[json.load(open(os.path.join(o.source, 'vertex_indices.json')))['idx_to_landmark_verts']]
    lips = np.min([np.linalg.norm(S[:n] - lm[i], axis=1) for i in range(48, 68)], axis=0) < 0.8
    print('\n| expression | pure round trip e_disp % | of it, boundary vertices | of it, within 8 mm of the lips |' +
          (' through the truth % | of it, lips |\n|---|---|---|---|---|---|' if truth_trip else '\n|---|---|---|---|'))
    for name, parts in EXPRESSIONS.items():
        D = sum(w * (read_obj(os.path.join(o.source, s + '.obj'))[0] - S) for s, w in parts)
        err = np.linalg.norm(round_trip(D) - D[:n], axis=1)
        den = np.linalg.norm(D[:n], axis=1).sum()
        line = '| %s | %.2f | %.2f | %.2f |' % (name, 100 * err.sum() / den, 100 * err[edge].sum() / den,
                                              100 * err[lips].sum() / den)
        if truth_trip:
            et = np.linalg.norm(truth_trip(D) - D[:n], axis=1)
            line += ' %.2f | %.2f |' % (100 * et.sum() / den, 100 * et[lips].sum() / den)
        print(line)


def truth_round_trip(S, SF, T, TF, truth, corners, bbary, reach=0.1, k=16):
    """The round trip through the truth (forward: truth, each target vertex's place on ICT) and its
    inverse (backward: the nearest true image of a target triangle within reach * its longest edge,
    else the pipeline's backward place: corners, bbary)."""
    from scipy.spatial import cKDTree
    from carry_experiments import closest_on_triangles
    n = len(bbary)
    face = SF[np.all(SF < FACE_END, axis=1)]

    def nearest_on(V, F, P):  # triangle, barycentrics and distance of the closest of k candidates
        _, nn = cKDTree(V[F].mean(1)).query(P, k)
        b, d2 = closest_on_triangles(P[:, None, :].repeat(k, 1), V[F[nn, 0]], V[F[nn, 1]], V[F[nn, 2]])
        j = np.argmin(d2, 1)
        r = np.arange(len(P))
        return nn[r, j], b[r, j], np.sqrt(d2[r, j])

    ft, fb, _ = nearest_on(S, face, truth)  # the truth's places as barycentrics on ICT's face part
    image = truth[TF]  # each target triangle's true image on ICT
    longest = np.max([np.linalg.norm(image[:, a] - image[:, (a + 1) % 3], axis=1) for a in range(3)], axis=0)
    bt, bb, bd = nearest_on(truth, TF, S[:n])
    covered = bd <= reach * longest[bt]
    back_tri = np.where(covered[:, None], TF[bt], corners)
    back_bary = np.where(covered[:, None], bb, bbary)
    print('through the truth: %d of %d ICT face vertices covered by the target' % (covered.sum(), n))

    def trip(field):
        on_target = np.einsum('nk,nkd->nd', fb, field[face[ft]])
        return np.einsum('nk,nkd->nd', back_bary, on_target[back_tri])
    return trip


if __name__ == '__main__':
    main()

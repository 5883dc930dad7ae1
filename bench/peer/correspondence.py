#!/usr/bin/python3
"""The mapping's correspondence error on an exported ground-truth target, where it lies, and what
it costs in e_disp.

  facexfer evaluate --protocol groundtruth --export DIR
  bench/peer/correspondence.py DIR/person-40k-face [DIR/person-5k-uniform ...]

Reads, per target folder (written by `facexfer evaluate --export`, bench/peer/README.md):
target.obj, target.landmarks.json, truth/ and facexfer/ (shapes in the raw format, and
correspondence.f32 in both: each target vertex's place on the source neutral, the truth's and
the mapping's, cm). Prints
  - the correspondence error |mapping's place - true place| in mm: mean, median, p90, p99;
  - the same by region (within 15 mm of an eye landmark, 12 mm of a lip landmark, 10 mm of the
    nose's, 15 mm of a brow's, the rest), with each region's share of the mean e_disp over eye
    shapes, mouth and jaw shapes and the others;
  - per eye, the mean vertical error (source y, mm) in three bands: the upper lid, the crease
    above it and the lower lid (negative: mapped lower on the source than the truth).
numpy only. Session 6 used it to find that the error is a smooth drift of the landmarks' thin-
plate prior (cheeks 2.5-4.5 mm up, the upper lids 1-2.5 mm down), not outliers.
"""
import json
import sys

import numpy as np


def read_obj(path):
    V, F = [], []
    with open(path) as f:
        for line in f:
            if line.startswith('v '):
                V.append([float(x) for x in line.split()[1:4]])
            elif line.startswith('f '):
                idx = [int(x.split('/')[0]) - 1 for x in line.split()[1:]]
                for k in range(1, len(idx) - 1):
                    F.append([idx[0], idx[k], idx[k + 1]])
    return np.array(V), np.array(F)


def landmark_positions(V, F, path):
    out = []
    for p in json.load(open(path))['landmarks']:
        if 'triangle' in p:
            out.append((np.array(p['bary'])[:, None] * V[F[p['triangle']]]).sum(0))
        else:
            out.append(V[p['vertex']])
    return np.array(out)


def raw(path, n):
    a = np.fromfile(path, np.float32)
    if a.size != 3 * n:
        sys.exit('%s: %d floats, expected %d (3 x %d vertices)' % (path, a.size, 3 * n, n))
    return a.reshape(-1, 3).astype(float)


def near(V, P, mm):
    # cm meshes: distances in mm are 10 x
    d = np.full(len(V), np.inf)
    for p in P:
        d = np.minimum(d, np.linalg.norm(V - p, axis=1) * 10)
    return d < mm


def report(folder):
    V, F = read_obj(folder + '/target.obj')
    lm = landmark_positions(V, F, folder + '/target.landmarks.json')
    n = len(V)
    truth_at = raw(folder + '/truth/correspondence.f32', n)
    ours_at = raw(folder + '/facexfer/correspondence.f32', n)
    e = np.linalg.norm(ours_at - truth_at, axis=1) * 10
    print('## %s (%d vertices)\n' % (folder, n))
    print('correspondence error mm: mean %.2f, median %.2f, p90 %.2f, p99 %.2f, max %.1f\n' %
          (e.mean(), np.median(e), np.percentile(e, 90), np.percentile(e, 99), e.max()))

    region = np.full(n, 'rest', dtype=object)
    region[near(V, lm[17:27], 15)] = 'brow'
    region[near(V, lm[27:36], 10)] = 'nose'
    region[near(V, lm[36:48], 15)] = 'eye'
    region[near(V, lm[48:68], 12)] = 'lip'
    names = [s['name'] for s in json.load(open(folder + '/truth/index.json'))['shapes']]
    rest = raw(folder + '/truth/rest.f32', n)
    share = {}
    for name in names:
        t = raw(folder + '/truth/%s.f32' % name, n) - rest
        f = raw(folder + '/facexfer/%s.f32' % name, n) - rest
        norm = np.linalg.norm(t, axis=1)
        if norm.max() < 0.01:  # moves nothing by 0.1 mm: left out, as evaluate does
            continue
        err = np.linalg.norm(f - t, axis=1) / norm.sum() * 100
        group = 'eye shapes' if name.startswith('eye') else (
            'mouth and jaw shapes' if name.startswith(('mouth', 'jaw')) else 'other shapes')
        share.setdefault(group, []).append({r: err[region == r].sum() for r in ('eye', 'lip', 'nose', 'brow', 'rest')})
    print('| region | vertices | corr. error mean mm | p90 mm | ' +
          ' | '.join('e_disp share, %s (%d)' % (g, len(v)) for g, v in share.items()) + ' |')
    print('|---|---|---|---|' + '---|' * len(share))
    for r in ('eye', 'lip', 'nose', 'brow', 'rest'):
        sel = region == r
        if not sel.any():
            continue
        cells = ' | '.join('%.2f' % np.mean([s[r] for s in v]) for v in share.values())
        print('| %s | %d | %.2f | %.2f | %s |' % (r, sel.sum(), e[sel].mean(), np.percentile(e[sel], 90), cells))
    print('| all | %d | %.2f | %.2f | %s |\n' % (n, e.mean(), np.percentile(e, 90), ' | '.join(
        '%.2f' % np.mean([sum(s.values()) for s in v]) for v in share.values())))

    dy = (ours_at - truth_at)[:, 1] * 10
    for side, first in (('right', 36), ('left', 42)):
        L = lm[first:first + 6]
        rel = (V - L.mean(0)) / np.linalg.norm(L[3] - L[0])
        across, depth = np.abs(rel[:, 0]) < 0.5, np.abs(rel[:, 2]) < 0.6
        cells = []
        for band, sel in (('upper lid', (rel[:, 1] > 0.05) & (rel[:, 1] < 0.35)),
                          ('crease', (rel[:, 1] >= 0.35) & (rel[:, 1] < 0.7)),
                          ('lower lid', (rel[:, 1] < -0.05) & (rel[:, 1] > -0.4))):
            sel = sel & across & depth
            cells.append('%s %s' % (band, '%+.2f mm (%d)' % (dy[sel].mean(), sel.sum()) if sel.any() else '-'))
        print('%s eye, mean vertical error: %s' % (side, ', '.join(cells)))
    print()


if __name__ == '__main__':
    if len(sys.argv) < 2 or sys.argv[1] in ('-h', '--help'):
        print(__doc__)
        sys.exit(0 if len(sys.argv) > 1 else 2)
    for folder in sys.argv[1:]:
        report(folder.rstrip('/'))

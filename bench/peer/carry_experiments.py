#!/usr/bin/python3
"""Alternatives to the mapping's carry (the landmarks' 3D thin-plate spline, then the closest
source point), scored by the correspondence error against the ground truth of an exported
target. A research bench, not the pipeline: plain closest points (normal agreement 0.3, the
source's face part only, ICT vertices 0-9408), none of the pipeline's region lists.

  facexfer evaluate --protocol groundtruth --export DIR
  bench/peer/carry_experiments.py DIR/person-40k-face [--source ICT_FOLDER]

Needs numpy and scipy (Debian: apt-get install python3-scipy). Prints one line per carry:
  tps68          the pipeline's carry: 3D thin-plate (phi = r) through the 68 landmark pairs
  kernel r^3, r^2 log r   the same with other radial kernels
  cylinder c     the same in cylindrical coordinates about a vertical axis c eye widths behind
                 the eyes (theta * radius, y, rho)
  icp k          tps68 refined k times: target vertices on a 1 cm grid carried, their closest
                 source points added as smoothing-spline pairs (lambda 1 cm, halved each time)
  geodesic       tps68 plus points at 1/4, 1/2, 3/4 of the shortest mesh paths between 19 pairs
                 of landmarks (mouth corner - jaw, nose - jaw, eye - jaw, ...)
  forward        the source warped onto the target (thin-plate the other way), the target's
                 vertices projected onto the warped source
Session 6 on person-40k-face (90 s), mean / median / p90 mm: tps68 2.57 / 1.94 / 5.74; r^3
7.26 / 3.20; r^2 log r 3.03 / 2.13; cylinder 1.3 2.61 / 1.92; icp 5 2.46 / 1.90 / 5.21; geodesic
3.63 / 2.48; forward 2.48 / 1.76 / 5.92. No carry tried beats tps68 by more than 5 %: the error is
the landmark prior's, a smooth drift that the surfaces' shapes do not pin down.
"""
import argparse
import json
import os
import sys

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from correspondence import read_obj  # noqa: E402  (the OBJ reader beside it)


def vertex_normals(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], n)
    return N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-12)


def closest_on_triangles(P, A, B, C):
    """Barycentrics and squared distance of the closest point of each triangle to P (broadcast)."""
    ab, ac, ap = B - A, C - A, P - A
    d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
    bp, cp = P - B, P - C
    d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
    d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    den = va + vb + vc
    den = np.where(np.abs(den) < 1e-30, 1e-30, den)
    v, w = vb / den, vc / den
    inside = (va >= 0) & (vb >= 0) & (vc >= 0)
    best = np.stack([1 - v - w, v, w], -1)
    q = best[..., 0:1] * A + best[..., 1:2] * B + best[..., 2:3] * C
    bd = np.where(inside, ((q - P) ** 2).sum(-1), np.inf)
    for X, Y, i, j in ((A, B, 0, 1), (B, C, 1, 2), (C, A, 2, 0)):
        e = Y - X
        t = np.clip(((P - X) * e).sum(-1) / np.maximum((e * e).sum(-1), 1e-30), 0, 1)
        b = np.zeros(P.shape[:-1] + (3,))
        b[..., i], b[..., j] = 1 - t, t
        q = b[..., 0:1] * A + b[..., 1:2] * B + b[..., 2:3] * C
        d = ((q - P) ** 2).sum(-1)
        take = ~inside & (d < bd)
        bd = np.where(take, d, bd)
        best = np.where(take[..., None], b, best)
    return best, bd


class Surface:
    """Closest points on a triangle mesh (candidates: the triangles around the k nearest vertices)."""

    def __init__(self, V, F, report_V=None):
        self.V, self.F = V, F
        self.report_V = V if report_V is None else report_V  # where the found points are read
        n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        self.tn = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        self.inc = [[] for _ in range(len(V))]
        for i, f in enumerate(F):
            for v in f:
                self.inc[v].append(i)
        self.used = np.unique(F)
        self.tree = cKDTree(V[self.used])
        self.width = max(len(x) for x in self.inc)

    def project(self, P, N, k=12, cos=0.3):
        _, nn = self.tree.query(P, k)
        nn = self.used[nn]
        cand = np.full((len(P), k * self.width), -1)
        for i in range(len(P)):
            s = list({t for v in nn[i] for t in self.inc[v]})
            cand[i, :len(s)] = s
        valid = cand >= 0
        c = np.where(valid, cand, 0)
        F, V = self.F, self.V
        b, dd = closest_on_triangles(P[:, None, :].repeat(c.shape[1], 1), V[F[c, 0]], V[F[c, 1]], V[F[c, 2]])
        agree = (self.tn[c] * N[:, None, :]).sum(-1) > cos
        d_agree = np.where(valid & agree, dd, np.inf)
        r = np.arange(len(P))
        j = np.argmin(d_agree, 1)
        none = np.isinf(d_agree[r, j])
        j = np.where(none, np.argmin(np.where(valid, dd, np.inf), 1), j)
        t, bb = c[r, j], b[r, j]
        return (bb[:, :, None] * self.report_V[F[t]]).sum(1), np.sqrt(dd[r, j]), agree[r, j]


def kernel(name):
    return {'r': lambda r: r, 'r3': lambda r: r ** 3,
            'r2logr': lambda r: r * r * np.log(np.maximum(r, 1e-12))}[name]


class ThinPlate:
    """f(p) = c + M p + sum_i w_i phi(|p - a_i|); smoothing lam_i on the diagonal (phi = r is
    conditionally negative definite: the smoothing term enters with a minus sign)."""

    def __init__(self, a, b, lam=None, phi='r'):
        _, keep = np.unique(np.round(a, 5), axis=0, return_index=True)  # coincident landmarks
        keep = np.sort(keep)
        a, b = a[keep], b[keep]
        lam = np.zeros(len(a)) if lam is None else np.asarray(lam)[keep]
        self.phi = kernel(phi)
        n = len(a)
        K = self.phi(np.linalg.norm(a[:, None] - a[None], axis=2)) - np.diag(lam)
        P = np.hstack([np.ones((n, 1)), a])
        A = np.zeros((n + 4, n + 4))
        A[:n, :n], A[:n, n:], A[n:, :n] = K, P, P.T
        rhs = np.zeros((n + 4, 3))
        rhs[:n] = b
        self.a, self.W = a, np.linalg.solve(A, rhs)

    def __call__(self, X):
        out = np.empty_like(X)
        n = len(self.a)
        for s in range(0, len(X), 4096):
            x = X[s:s + 4096]
            out[s:s + 4096] = self.phi(np.linalg.norm(x[:, None] - self.a[None], axis=2)) @ self.W[:n] + \
                self.W[n] + x @ self.W[n + 1:]
        return out

    def normals(self, X, N, h=1e-3):
        base = self(X)
        # Row k of J[i]: df/dx_k, so J[i] is the Jacobian's transpose and normals go by its inverse.
        J = np.stack([(self(X + h * np.eye(3)[k]) - base) / h for k in range(3)], 1)
        n = np.linalg.solve(J, N[:, :, None])[:, :, 0]
        return n / np.linalg.norm(n, axis=1, keepdims=True)


def mesh_graph(V, F):
    E = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), 1), axis=0)
    w = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    return coo_matrix((np.r_[w, w], (np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]])), shape=(len(V),) * 2).tocsr()


def path_points(G, V, a, b, fractions):
    _, pred = dijkstra(G, indices=a, return_predecessors=True)
    p = [b]
    while p[-1] != a and pred[p[-1]] >= 0:
        p.append(pred[p[-1]])
    P = V[p[::-1]]
    s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    out = []
    for f in fractions:
        k = min(max(np.searchsorted(s, f * s[-1]), 1), len(s) - 1)
        u = (f * s[-1] - s[k - 1]) / max(s[k] - s[k - 1], 1e-12)
        out.append(P[k - 1] * (1 - u) + P[k] * u)
    return np.array(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('folder', help='an exported target: DIR/<name> of `facexfer evaluate --export DIR`')
    ap.add_argument('--source', default=os.path.join(os.path.dirname(__file__), '../../../shared/data/ict-facekit'))
    o = ap.parse_args()
    SV, SF = read_obj(os.path.join(o.source, 'generic_neutral_mesh.obj'))
    TV, TF = read_obj(os.path.join(o.folder, 'target.obj'))
    truth = np.fromfile(os.path.join(o.folder, 'truth/correspondence.f32'), np.float32).reshape(-1, 3).astype(float)
    ours = np.fromfile(os.path.join(o.folder, 'facexfer/correspondence.f32'), np.float32).reshape(-1, 3).astype(float)
    slm = SV[json.load(open(os.path.join(o.source, 'vertex_indices.json')))['idx_to_landmark_verts']]
    tlm = np.array([(np.array(p['bary'])[:, None] * TV[TF[p['triangle']]]).sum(0) if 'triangle' in p else TV[p['vertex']]
                    for p in json.load(open(os.path.join(o.folder, 'target.landmarks.json')))['landmarks']])
    SF = SF[np.all(SF < 9409, axis=1)]  # ICT's face part
    TN = vertex_normals(TV, TF)
    source = Surface(SV, SF)

    def line(name, q):
        e = np.linalg.norm(q - truth, axis=1) * 10
        print('%-22s mean %.2f  median %.2f  p90 %.2f  p99 %.2f mm' %
              (name, e.mean(), np.median(e), np.percentile(e, 90), np.percentile(e, 99)), flush=True)

    def carried(tp, onto=source, points=TV, normals=TN):
        return onto.project(tp(points), tp.normals(points, normals))

    line('pipeline (exported)', ours)
    tp = ThinPlate(tlm, slm)
    line('tps68', carried(tp)[0])
    for phi in ('r3', 'r2logr'):
        line('kernel ' + phi, carried(ThinPlate(tlm, slm, phi=phi))[0])

    for c in (1.0, 1.3):
        def cyl(V, lm):
            w = np.linalg.norm(lm[45] - lm[36])
            axis = (lm[36] + lm[45]) / 2 - np.array([0, 0, c * w])
            dx, dz = V[:, 0] - axis[0], V[:, 2] - axis[2]
            return np.stack([np.arctan2(dx, dz) * c * w, V[:, 1], np.hypot(dx, dz)], 1)
        cs, ct = cyl(SV, slm), cyl(TV, tlm)
        line('cylinder %.1f' % c, carried(ThinPlate(cyl(tlm, tlm), cyl(slm, slm)), Surface(cs, SF, SV), ct,
                                          vertex_normals(ct, TF))[0])

    key = np.floor(TV / 1.0).astype(int)
    nodes = np.sort(np.unique(key, axis=0, return_index=True)[1])
    X, N, lam = tp(TV), tp.normals(TV, TN), 1.0
    for it in range(5):
        qn, dn, an = source.project(X[nodes], N[nodes])
        ok = (dn < 1.0) & an
        tpk = ThinPlate(np.vstack([tlm, TV[nodes[ok]]]), np.vstack([slm, qn[ok]]),
                        np.r_[np.zeros(68), np.full(ok.sum(), lam)])
        X, N, lam = tpk(TV), tpk.normals(TV, TN), lam / 2
    line('icp 5', source.project(X, N)[0])

    pairs = [(48, 4), (48, 3), (48, 5), (31, 2), (31, 1), (35, 14), (35, 15), (54, 12), (54, 13), (54, 11), (57, 8),
             (58, 7), (56, 9), (41, 2), (40, 3), (46, 14), (47, 13), (36, 0), (45, 16)]
    GS, GT = mesh_graph(SV, SF), mesh_graph(TV, TF)
    sa, ta = [], []
    for a, b in pairs:
        nearest = lambda V, p: int(np.argmin(np.linalg.norm(V - p, axis=1)))
        sa.append(path_points(GS, SV, nearest(SV, slm[a]), nearest(SV, slm[b]), (0.25, 0.5, 0.75)))
        ta.append(path_points(GT, TV, nearest(TV, tlm[a]), nearest(TV, tlm[b]), (0.25, 0.5, 0.75)))
    line('geodesic', carried(ThinPlate(np.vstack([tlm] + ta), np.vstack([slm] + sa)))[0])

    warp = ThinPlate(slm, tlm)
    line('forward', Surface(warp(SV), SF, SV).project(TV, TN)[0])


if __name__ == '__main__':
    main()

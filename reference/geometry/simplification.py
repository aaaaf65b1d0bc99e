"""Quadric error metric (QEM) simplification by edge collapse (Garland & Heckbert 1997).

Algorithm
---------
1. Every face plane n . x + d = 0 (unit n) gives a fundamental quadric
   K = w [n; d][n; d]^T with w = 1 (default) or, with ``area_weighted``,
   w = area / mean area.  Each vertex quadric Q_v is the sum of the K of its
   faces.  Unweighted is the default: area weighting lets small faces on
   sharp, finely tessellated features (the bunny's ear tips) be collapsed
   cheaply, which costs Hausdorff distance there.
2. Candidate pairs are the mesh edges.  Collapsing (u, v) costs
   v^T (Q_u + Q_v) v at the optimal position, the solution of
   A x = -b for Q = [[A, b], [b^T, c]]; when A is singular or ill-conditioned
   (det A <= 1e-6 trace(A)^3, e.g. flat or cylindrical neighbourhoods) the
   minimiser of the quadric on the segment [u, v] is used (closed form).
3. Collapses are taken cheapest first from a heapq priority queue with lazy
   invalidation: every entry carries the version counters of both endpoints
   and is skipped when either vertex changed since it was pushed.
4. A collapse is rejected when it would

   * break manifoldness: the link condition Lk(u) ∩ Lk(v) = Lk(uv) (with a
     virtual vertex joined to the boundary, so an interior edge between two
     boundary vertices is refused), or leave the merged vertex with fewer
     than three neighbours;
   * flip or squash a face: for each surviving face around u and v, the new
     normal n1 must keep n0 . n1 > min_normal_dot |n0| |n1|, and the two edges
     of the face at the moved vertex must not be nearly collinear
     (|cos| <= 0.9999, after the needle guard of Fast-Quadric-Mesh-Simplification),
     since a needle's normal is unstable and can drift past 90 degrees over
     later collapses; and the new normal must also keep a positive dot product
     with the input normal of the face it descends from (faces keep their index
     through collapses), so small turns cannot add up to a flip;
   * move the boundary (``preserve_boundary=True``): an edge with both ends on
     the boundary is never collapsed, and an edge with one boundary end
     collapses onto that end, so boundary vertices and boundary edges are kept
     exactly.

5. Refinement (``refine`` iterations, default 3): with the connectivity fixed,
   the vertices are moved by weighted least squares toward the input surface
   (input vertices tied to their closest points on the result, result vertices
   and face centroids tied to their closest points on the input, residuals
   reweighted toward an L^3 fit), keeping only moves that flip or squash no
   face; see :func:`_fit_to_input`.  Boundary vertices stay put when
   ``preserve_boundary``.

The greedy loop over collapses is Python; each collapse touches only the
adjacency sets (vertex -> faces, vertex -> neighbours) of its two vertices.
"""

from __future__ import annotations

import heapq
import math
import operator

import numpy as np
import scipy.sparse as sparse
from scipy.sparse.linalg import splu

from .distance import ClosestPoints, closest_point_on_mesh
from .mesh import (
    boundary_vertices,
    check_manifold,
    face_areas,
    remove_unreferenced_vertices,
    validate_mesh,
)

__all__ = ["simplify_qem", "face_quadrics", "vertex_quadrics", "quadric_error"]

# Q is stored as its 10 distinct entries: (a11, a12, a13, b1, a22, a23, b2, a33, b3, c)
_CONDITION = 1e-6
# a new face whose edges at the moved vertex have |cos| above this is a needle: refuse
_NEEDLE_COS = 0.9999


def face_quadrics(vertices, faces, area_weighted=True):
    """(F, 10) fundamental quadrics K = w p p^T of the face planes p = (n, d)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    d = -np.einsum("ij,ij->i", normal, a)
    plane = np.column_stack([normal, d])  # (F, 4)
    if area_weighted:
        area = face_areas(vertices, faces)
        weight = area / area.mean() if area.mean() > 0 else np.ones(len(faces))
    else:
        weight = np.ones(len(faces))
    rows, cols = np.triu_indices(4)
    return weight[:, None] * plane[:, rows] * plane[:, cols]


def vertex_quadrics(vertices, faces, area_weighted=True):
    """(N, 10) vertex quadrics: sum of the quadrics of the faces around each vertex."""
    k = face_quadrics(vertices, faces, area_weighted)
    q = np.zeros((len(vertices), 10))
    for corner in range(3):
        np.add.at(q, faces[:, corner], k)
    return q


def quadric_error(q, x, y, z):
    """v^T Q v for v = (x, y, z, 1)."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, c = q
    return (
        a11 * x * x + 2 * a12 * x * y + 2 * a13 * x * z + 2 * b1 * x
        + a22 * y * y + 2 * a23 * y * z + 2 * b2 * y
        + a33 * z * z + 2 * b3 * z
        + c
    )


def _optimal_point(q):
    """Solve A x = -b by Cramer's rule; None when A is ill-conditioned."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, _ = q
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    det = a11 * c11 + a12 * c12 + a13 * c13
    trace = a11 + a22 + a33
    if not det > _CONDITION * trace * trace * trace:
        return None
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    # x = -A^{-1} b with A^{-1} = adj(A) / det (A symmetric)
    x = -(c11 * b1 + c12 * b2 + c13 * b3) / det
    y = -(c12 * b1 + c22 * b2 + c23 * b3) / det
    z = -(c13 * b1 + c23 * b2 + c33 * b3) / det
    return (x, y, z)


def _add(q1, q2):
    return tuple(map(operator.add, q1, q2))


def _best_on_segment(q, pu, pv):
    """Minimiser of v^T Q v on the segment [pu, pv] (closed form; the quadric is convex)."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, _ = q
    dx, dy, dz = pv[0] - pu[0], pv[1] - pu[1], pv[2] - pu[2]
    # gradient / 2 at pu: A pu + b, and curvature along d: d^T A d
    gx = a11 * pu[0] + a12 * pu[1] + a13 * pu[2] + b1
    gy = a12 * pu[0] + a22 * pu[1] + a23 * pu[2] + b2
    gz = a13 * pu[0] + a23 * pu[1] + a33 * pu[2] + b3
    slope = gx * dx + gy * dy + gz * dz
    curvature = (a11 * dx * dx + a22 * dy * dy + a33 * dz * dz
                 + 2 * (a12 * dx * dy + a13 * dx * dz + a23 * dy * dz))
    if curvature > 0:
        t = min(1.0, max(0.0, -slope / curvature))
    else:  # flat along the edge: the cost is linear (or constant) in t
        t = 0.5 if slope == 0 else (0.0 if slope > 0 else 1.0)
    return (pu[0] + t * dx, pu[1] + t * dy, pu[2] + t * dz)


class _Simplifier:
    """Mutable adjacency for greedy edge collapse (one instance per call)."""

    def __init__(self, vertices, faces, preserve_boundary, area_weighted, min_normal_dot):
        self.pos = [tuple(p) for p in vertices.tolist()]
        self.quadric = [tuple(q) for q in vertex_quadrics(vertices, faces, area_weighted).tolist()]
        self.faces = faces.tolist()
        # unit input normal of every face: a face keeps its index through collapses, so a
        # surviving face can be checked against its ancestor (no slow drift into a flip)
        self.input_normal = [tuple(n) for n in _unit_normals(vertices, faces).tolist()]
        self.face_alive = [True] * len(faces)
        self.n_faces = len(faces)
        n = len(vertices)
        self.vertex_faces = [set() for _ in range(n)]
        self.neighbours = [set() for _ in range(n)]
        for fi, (a, b, c) in enumerate(self.faces):
            self.vertex_faces[a].add(fi)
            self.vertex_faces[b].add(fi)
            self.vertex_faces[c].add(fi)
            self.neighbours[a].update((b, c))
            self.neighbours[b].update((a, c))
            self.neighbours[c].update((a, b))
        self.boundary = boundary_vertices(faces, n).tolist()
        self.alive = [True] * n
        self.version = [0] * n
        self.preserve_boundary = preserve_boundary
        self.min_normal_dot = min_normal_dot
        self.heap = []

    # ---- cost -----------------------------------------------------------
    def collapse_target(self, u, v):
        """(cost, position, survivor, removed) for collapsing edge (u, v), or None if forbidden."""
        if self.preserve_boundary:
            bu, bv = self.boundary[u], self.boundary[v]
            if bu and bv:
                return None  # would move the boundary curve
            if bv:
                u, v = v, u  # the boundary vertex survives, in place
            if bu or bv:
                p = self.pos[u]
                return quadric_error(_add(self.quadric[u], self.quadric[v]), *p), p, u, v
        q = _add(self.quadric[u], self.quadric[v])
        p = _optimal_point(q)
        if p is not None:
            return quadric_error(q, *p), p, u, v
        best = _best_on_segment(q, self.pos[u], self.pos[v])
        return quadric_error(q, *best), best, u, v

    def push(self, u, v):
        target = self.collapse_target(u, v)
        if target is None:
            return
        cost, p, survivor, removed = target
        heapq.heappush(
            self.heap,
            (max(cost, 0.0), survivor, removed, p, self.version[survivor], self.version[removed]),
        )

    # ---- validity -------------------------------------------------------
    def edge_faces(self, u, v):
        return self.vertex_faces[u] & self.vertex_faces[v]

    def link_condition(self, u, v, shared_faces):
        """Lk(u) ∩ Lk(v) = Lk(uv), counting a virtual vertex on the boundary."""
        opposite = set()
        for fi in shared_faces:
            opposite.update(self.faces[fi])
        opposite.discard(u)
        opposite.discard(v)
        common = self.neighbours[u] & self.neighbours[v]
        if common != opposite:
            return False
        if self.boundary[u] and self.boundary[v] and len(shared_faces) != 1:
            return False  # an interior edge joining two boundary points would pinch the surface
        # the merged vertex must keep at least three neighbours (no collapse of a tetrahedron)
        return len(self.neighbours[u] | self.neighbours[v]) - 2 >= 3

    def normals_ok(self, u, v, p, shared_faces):
        """No surviving face around u or v may flip or degenerate when u, v move to p."""
        pos = self.pos
        for fi in (self.vertex_faces[u] | self.vertex_faces[v]) - shared_faces:
            a, b, c = self.faces[fi]
            pa, pb, pc = pos[a], pos[b], pos[c]
            n0 = _triangle_normal(pa, pb, pc)
            qa = p if a == u or a == v else pa
            qb = p if b == u or b == v else pb
            qc = p if c == u or c == v else pc
            n1 = _triangle_normal(qa, qb, qc)
            dot = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2]
            len0 = math.sqrt(n0[0] ** 2 + n0[1] ** 2 + n0[2] ** 2)
            len1 = math.sqrt(n1[0] ** 2 + n1[1] ** 2 + n1[2] ** 2)
            if not dot > self.min_normal_dot * len0 * len1:
                return False
            m = self.input_normal[fi]
            if not m[0] * n1[0] + m[1] * n1[1] + m[2] * n1[2] > 0.0:
                return False  # turned away from the input face it descends from
            # needle guard: the two edges at the moved corner must not be (nearly) collinear
            if a == u or a == v:
                other1, other2 = qb, qc
            elif b == u or b == v:
                other1, other2 = qc, qa
            else:
                other1, other2 = qa, qb
            if _abs_cos(p, other1, other2) > _NEEDLE_COS:
                return False
        return True

    # ---- the collapse ---------------------------------------------------
    def collapse(self, u, v, p, shared_faces):
        """Merge v into u placed at p, updating the adjacency sets of the neighbourhood."""
        for fi in shared_faces:
            self.face_alive[fi] = False
            for w in self.faces[fi]:
                self.vertex_faces[w].discard(fi)
        self.n_faces -= len(shared_faces)
        for fi in self.vertex_faces[v]:
            face = self.faces[fi]
            face[face.index(v)] = u
            self.vertex_faces[u].add(fi)
        self.vertex_faces[v] = set()
        for w in self.neighbours[v]:
            self.neighbours[w].discard(v)
            if w != u:
                self.neighbours[w].add(u)
                self.neighbours[u].add(w)
        self.neighbours[u].discard(v)
        self.neighbours[v] = set()
        self.pos[u] = p
        self.quadric[u] = _add(self.quadric[u], self.quadric[v])
        self.boundary[u] = self.boundary[u] or self.boundary[v]
        self.alive[v] = False
        self.version[u] += 1
        self.version[v] += 1
        for w in self.neighbours[u]:
            self.push(u, w)

    def run(self, target_faces, max_error):
        for u in range(len(self.pos)):
            for w in self.neighbours[u]:
                if u < w:
                    self.push(u, w)
        heap = self.heap
        while heap and self.n_faces > target_faces:
            cost, u, v, p, ver_u, ver_v = heapq.heappop(heap)
            if not (self.alive[u] and self.alive[v]):
                continue
            if ver_u != self.version[u] or ver_v != self.version[v]:
                continue  # stale: an endpoint changed after this entry was pushed
            if max_error is not None and cost > max_error:
                break
            shared = self.edge_faces(u, v)
            if not shared or not self.link_condition(u, v, shared):
                continue
            if not self.normals_ok(u, v, p, shared):
                continue
            self.collapse(u, v, p, shared)

    def result(self):
        """(vertices, faces, fixed): compacted mesh and its vertices that must not move."""
        faces = np.array(
            [f for f, ok in zip(self.faces, self.face_alive) if ok], dtype=np.int64
        ).reshape(-1, 3)
        vertices = np.array(self.pos, dtype=np.float64)
        v, f, kept = remove_unreferenced_vertices(vertices, faces)
        fixed = np.array(self.boundary, dtype=bool)[kept] if self.preserve_boundary else np.zeros(len(v), bool)
        return v, f, fixed


def _unit_normals(vertices, faces):
    n = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def _abs_cos(p, q, r):
    """|cos| of the angle at p between p->q and p->r (1.0 for a zero-length edge)."""
    ux, uy, uz = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    vx, vy, vz = r[0] - p[0], r[1] - p[1], r[2] - p[2]
    lu = math.sqrt(ux * ux + uy * uy + uz * uz)
    lv = math.sqrt(vx * vx + vy * vy + vz * vz)
    if lu == 0.0 or lv == 0.0:
        return 1.0
    return abs(ux * vx + uy * vy + uz * vz) / (lu * lv)


def _triangle_normal(a, b, c):
    # (b - a) x (c - a)
    ux, uy, uz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    vx, vy, vz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    return (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx)


# ---- refinement: fit the simplified vertices to the input surface -----------
# barycentric points of each simplified face that are pulled onto the input
_BACK_POINTS = np.array([[1 / 3, 1 / 3, 1 / 3]])


def _barycentric(p, a, b, c):
    """Barycentric coordinates of p (on triangle abc), clipped into the triangle."""
    e0, e1, e2 = b - a, c - a, p - a
    d00, d01, d11 = (e0 * e0).sum(1), (e0 * e1).sum(1), (e1 * e1).sum(1)
    d20, d21 = (e2 * e0).sum(1), (e2 * e1).sum(1)
    den = d00 * d11 - d01 * d01
    den = np.where(den > 0, den, 1.0)
    y = (d11 * d20 - d01 * d21) / den
    z = (d00 * d21 - d01 * d20) / den
    w = np.clip(np.column_stack([1.0 - y - z, y, z]), 0.0, 1.0)
    total = w.sum(1, keepdims=True)
    return np.divide(w, total, out=np.full_like(w, 1 / 3), where=total > 0)


def _cross(v, f):
    return np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])


def _input_normal_ok(on_input, n0, v, f, faces):
    """For the given faces of (v, f): normal agrees with the input face nearest its centroid
    (`on_input`: the ClosestPoints index of the input)."""
    _, _, nearest = on_input.query(v[f[faces]].mean(axis=1))
    return np.einsum("ij,ij->i", _cross(v, f[faces]), n0[nearest]) > 0


def _fit_to_input(v0, f0, v, f, fixed, iterations, min_normal_dot, power=3.0, damping=1e-2):
    """Move the simplified vertices to reduce their two-sided distance to the input.

    Each iteration is one weighted linear least-squares step in the spirit of the
    fitting stage of Hoppe et al., *Mesh Optimization* (1993), with the
    connectivity fixed:

    * every input vertex is tied to its closest point on the simplified mesh,
      written as a barycentric combination of that face's vertices;
    * every simplified vertex and face centroid is tied to its closest point on
      the input (so the surface is also pulled back where it bridges a cavity);
    * residuals are reweighted by (d / mean d)^(power - 2) (iteratively
      reweighted least squares for an L^power fit, which leans toward the
      largest deviations that the Hausdorff distance sees, not only the mean);
    * a damping term ``damping * mean(diag)`` |x - x_current|^2 keeps the system
      regular where few points pull.

    A move is then kept only where it creates no new flipped or degenerate face:
    each face must keep n_old . n_new > min_normal_dot |n_old| |n_new| and agree
    with the input normal nearest its centroid; the vertices of faces that fail
    are put back (repeated until none fails).  ``fixed`` vertices never move.
    """
    n = len(v)
    n_input = _cross(v0, f0)
    on_input = ClosestPoints(v0, f0)        # the input never moves: one index for every query
    forward = v0[np.unique(f0)]
    m = len(forward)
    # faces already at odds with the input normal (rare) are exempt from that check
    was_ok = _input_normal_ok(on_input, n_input, v, f, np.arange(len(f)))
    for _ in range(iterations):
        d_fwd, closest, face = closest_point_on_mesh(v, f, forward)
        w_fwd = _barycentric(closest, v[f[face, 0]], v[f[face, 1]], v[f[face, 2]])
        back = np.vstack([v, np.einsum("kj,fjd->fkd", _BACK_POINTS, v[f]).reshape(-1, 3)])
        d_back, target_back, _ = on_input.query(back)
        k = len(_BACK_POINTS)
        rows = np.concatenate([np.repeat(np.arange(m), 3), m + np.arange(n),
                               m + n + np.repeat(np.arange(len(f) * k), 3)])
        cols = np.concatenate([f[face].ravel(), np.arange(n), np.repeat(f, k, axis=0).ravel()])
        vals = np.concatenate([w_fwd.ravel(), np.ones(n), np.tile(_BACK_POINTS, (len(f), 1)).ravel()])
        target = np.vstack([forward, target_back])
        d = np.concatenate([d_fwd, d_back])
        scale = d.mean()
        if not scale > 0:
            break  # already on the input
        weight = (np.maximum(d, 1e-3 * scale) / scale) ** (power - 2.0)
        a = sparse.csr_matrix((vals, (rows, cols)), shape=(len(target), n))
        normal = (a.T @ sparse.diags(weight) @ a).tocsc()
        lam = damping * normal.diagonal().mean()
        rhs = a.T @ (weight[:, None] * target) + lam * v
        x = splu((normal + lam * sparse.identity(n, format="csc")).tocsc()).solve(rhs)
        x[fixed] = v[fixed]
        # keep only moves that flip or squash nothing
        n_old = _cross(v, f)
        len_old = np.linalg.norm(n_old, axis=1)
        for _round in range(100):
            n_new = _cross(x, f)
            turn = np.einsum("ij,ij->i", n_old, n_new)
            bad = ~(turn > min_normal_dot * len_old * np.linalg.norm(n_new, axis=1))
            moved = np.flatnonzero(~bad & was_ok & (x[f] != v[f]).any(axis=(1, 2)))
            if len(moved):
                bad[moved[~_input_normal_ok(on_input, n_input, x, f, moved)]] = True
            if not bad.any():
                break
            corners = f[bad].ravel()
            x[corners] = v[corners]
        v = x
    return v


def simplify_qem(
    vertices,
    faces,
    target_faces=None,
    preserve_boundary=True,
    max_error=None,
    *,
    area_weighted=False,
    min_normal_dot=0.2,
    refine=3,
):
    """Simplify a manifold triangle mesh by quadric-error edge collapse.

    Parameters
    ----------
    vertices, faces : (N, 3) float and (F, 3) int arrays (not modified)
    target_faces : stop when at most this many faces remain.  When both
        ``target_faces`` and ``max_error`` are None, the target is F // 2.
    preserve_boundary : keep boundary vertices and edges exactly (see module doc)
    max_error : stop before the first collapse whose quadric cost exceeds this
        (squared length units, area weighting normalised by the mean area);
        may be combined with ``target_faces``
    area_weighted : weight each face plane by area / mean area, or by 1 (default)
    min_normal_dot : a collapse is refused when a surviving face normal turns
        so that cos(angle) <= this (0.2, as in Fast-Quadric-Mesh-Simplification;
        0 would only reject outright flips and degenerate faces)
    refine : number of fitting iterations after the collapses (module doc, step 5);
        0 returns the plain greedy QEM result

    Returns
    -------
    (vertices, faces) compacted: only referenced vertices, re-indexed faces.
    The target may not be reached when every remaining collapse is forbidden.
    """
    v, f = validate_mesh(vertices, faces)
    check_manifold(f, len(v))
    if target_faces is None:
        target_faces = len(f) // 2 if max_error is None else 0
    if int(target_faces) != target_faces or target_faces < 0:
        raise ValueError(f"target_faces must be a non-negative integer, got {target_faces!r}")
    if max_error is not None and not (float(max_error) >= 0):
        raise ValueError(f"max_error must be a non-negative number, got {max_error!r}")
    if not -1.0 <= float(min_normal_dot) < 1.0:
        raise ValueError("min_normal_dot must lie in [-1, 1)")
    simplifier = _Simplifier(v, f, bool(preserve_boundary), bool(area_weighted), float(min_normal_dot))
    simplifier.run(int(target_faces), None if max_error is None else float(max_error))
    out_v, out_f, fixed = simplifier.result()
    if refine and len(out_f) < len(f):
        out_v = _fit_to_input(v, f, out_v, out_f, fixed, int(refine), float(min_normal_dot))
    return out_v, out_f

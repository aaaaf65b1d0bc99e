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

5. Refinement (``refine`` iterations, default 3 here): with the connectivity fixed,
   the vertices are moved by weighted least squares toward the input surface
   (input vertices tied to their closest points on the result, result vertices
   and face centroids tied to their closest points on the input, residuals
   reweighted toward an L^3 fit), keeping only moves that flip or squash no
   face; see :func:`_fit_to_input`.  Boundary vertices stay put when
   ``preserve_boundary``.

The greedy loop over collapses is Python; each collapse touches only the
adjacency sets (vertex -> faces, vertex -> neighbours) of its two vertices.
This heap loop (``method="heap"``) is the definition.  The default,
``method="batched"`` (``batched_collapse.py``), collapses by the same costs
(``qem.py``) and checks in vectorised rounds of independent collapses, and fits
with approximate closest points and damped, balanced weights of which one iteration
on a large input already beats the heap's three (:func:`_fit_to_input`);
``benchmarks/geometry.py`` prints both, their speed and their distances (on the
235k-face bunny to 10%, the batched path 12x faster, closer to the input on both
measures).
"""

from __future__ import annotations

import heapq
import math
import operator
import sys
import time

import numpy as np

from shaderlab.extras import require
from shaderlab.geometry.batched_collapse import BatchedCollapse
from shaderlab.geometry.distance import (
    ClosestPoints,
    ClosestPointsNearVertex,
    closest_point_on_mesh,
    closest_point_on_triangles,
)
from shaderlab.geometry.mesh import (
    boundary_vertices,
    check_manifold,
    face_normals,
    remove_unreferenced_vertices,
    unique_edges,
    validate_mesh,
)
from shaderlab.geometry.qem import (
    NEEDLE_COS,
    best_on_segment,
    face_quadrics,
    optimal_point,
    quadric_error,
    vertex_quadrics,
)

sparse = require("scipy.sparse", "geometry")
splu = require("scipy.sparse.linalg", "geometry").splu

__all__ = ["simplify_qem", "face_quadrics", "vertex_quadrics", "quadric_error", "METHODS"]


def _add(q1, q2):
    return tuple(map(operator.add, q1, q2))


class _Simplifier:
    """Mutable adjacency for greedy edge collapse (one instance per call)."""

    def __init__(self, vertices, faces, preserve_boundary, area_weighted, min_normal_dot):
        self.pos = [tuple(p) for p in vertices.tolist()]
        normals = face_normals(vertices, faces)
        self.quadric = [tuple(q) for q in vertex_quadrics(vertices, faces, area_weighted, normals).tolist()]
        self.faces = faces.tolist()
        # unit input normal of every face: a face keeps its index through collapses, so a
        # surviving face can be checked against its ancestor (no slow drift into a flip)
        self.input_normal = [tuple(n) for n in normals.tolist()]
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
        p = optimal_point(q)
        if p is not None:
            return quadric_error(q, *p), p, u, v
        best = best_on_segment(q, self.pos[u], self.pos[v])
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
            if _abs_cos(p, other1, other2) > NEEDLE_COS:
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

    def run(self, target_faces, max_error, progress=None):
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
            if progress is not None and not self.n_faces % 1024:
                progress(self.n_faces)

    def result(self):
        """(vertices, faces, fixed): compacted mesh and its vertices that must not move."""
        faces = np.array([f for f, ok in zip(self.faces, self.face_alive) if ok], dtype=np.int64).reshape(-1, 3)
        vertices = np.array(self.pos, dtype=np.float64)
        v, f, kept = remove_unreferenced_vertices(vertices, faces)
        fixed = np.array(self.boundary, dtype=bool)[kept] if self.preserve_boundary else np.zeros(len(v), bool)
        return v, f, fixed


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


def _solve_spd(a, b, x0, rtol=1e-12, max_iterations=500):
    """x with a x = b (columns of b at once), for a sparse symmetric positive definite a:
    conjugate gradients preconditioned by the diagonal (Jacobi), started from x0.

    The fit's damped normal equations are diagonally dominant enough that 20-25 iterations
    reach a residual of rtol |b| from scratch, and its solution is near the current vertices
    (x0): on the 235k bunny's fit 0.6x the time of SuperLU's symmetric mode, the same x to
    1e-10.  Not converged within max_iterations (an ill-conditioned system, not met in the
    fit), SuperLU solves it directly."""
    x = np.array(x0, dtype=np.float64)
    inverse_diagonal = 1.0 / a.diagonal()[:, None]
    r = b - a @ x
    z = inverse_diagonal * r
    p = z.copy()
    rz = (r * z).sum(axis=0)
    bound = rtol * np.linalg.norm(b, axis=0)
    for _ in range(max_iterations):
        if (np.linalg.norm(r, axis=0) <= bound).all():
            return x
        ap = a @ p
        curvature = (p * ap).sum(axis=0)  # 0 only in a column already solved exactly
        alpha = np.divide(rz, curvature, out=np.zeros_like(rz), where=curvature > 0)
        x += alpha * p
        r -= alpha * ap
        z = inverse_diagonal * r
        rz, rz_old = (r * z).sum(axis=0), rz
        p = z + np.divide(rz, rz_old, out=np.zeros_like(rz), where=rz_old > 0) * p
    lu = splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    return lu.solve(b)


def _input_normal_ok(on_input, n0, v, f, faces):
    """For the given faces of (v, f): normal agrees with the input face nearest its centroid
    (`on_input`: the ClosestPoints index of the input)."""
    _, _, nearest = on_input.query(v[f[faces]].mean(axis=1))
    return np.einsum("ij,ij->i", _cross(v, f[faces]), n0[nearest]) > 0


def _fit_to_input(
    v0, f0, v, f, fixed, iterations, min_normal_dot, power=3.0, damping=1e-2, fast=False, input_normals=None
):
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

    ``fast=True`` (the batched path) finds the ties faster and weighs them so that
    one iteration does better on a large input than the heap's three (the heap's fit
    stays as it was, the baseline that ``benchmarks/geometry.py`` compares against):

    * closest points on the input among the triangles around the nearest input
      vertex (the input is fine, see :class:`ClosestPointsNearVertex`), and the input
      face nearest each centroid from that same query also serves the normal check;
      on the simplified mesh, among the owners of the 4 nearest cover points.  Both
      once: later iterations project each point onto the same face again (on the 235k
      bunny the same distances as with ties found anew, 0.39 s sooner; on the
      3,674-face one, four iterations reach 0.1675 / 0.0251 so and 0.1694 / 0.0250 with
      ties found anew, Hausdorff / mean);
    * the two directions weigh alike, as in the mean distance that measures the
      result: the rows tied to the input (vertices and centroids, n + F of them) are
      scaled by m / (n + F) against the m input vertices.  Unscaled, the input's many
      rows pull the simplified vertex at a sharp tip (the ear) out past the input's tip;
    * damped reweighting: each iteration's weights are the geometric mean of the new
      L^power weights and the last iteration's (starting from 1).  Undamped, the
      reweighting swings between two states (on the 235k bunny the Hausdorff distance
      alternates 0.0049, 0.0038, 0.0047, 0.0038, ... over iterations).
    """
    n = len(v)
    n_input = _cross(v0, f0) if input_normals is None else input_normals  # only their signs count
    # the input never moves: one index for every query
    on_input = ClosestPointsNearVertex(v0, f0) if fast else ClosestPoints(v0, f0)
    forward = v0[np.bincount(f0.ravel(), minlength=len(v0)) > 0]  # the input's used vertices
    m = len(forward)
    k = len(_BACK_POINTS)
    was_ok = None  # faces already at odds with the input normal (rare) are exempt from that check
    if not fast:
        was_ok = _input_normal_ok(on_input, n_input, v, f, np.arange(len(f)))
    back_scale = m / (n + k * len(f)) if fast else 1.0
    previous_weight = 1.0
    for iteration in range(iterations):
        fresh = iteration == 0 or not fast  # else: the same faces as before, moved
        if not fast:
            d_fwd, closest, face = closest_point_on_mesh(v, f, forward)
        elif fresh:
            d_fwd, closest, face = ClosestPoints(v, f).query(forward, k_start=4, certified=False)
        tied = [v.take(f[face, j], axis=0) for j in range(3)]  # the corners of each tied face
        if not fresh:
            closest = closest_point_on_triangles(forward, *tied)
            d_fwd = np.linalg.norm(forward - closest, axis=1)
        w_fwd = _barycentric(closest, *tied)
        back = np.vstack([v, np.einsum("kj,fjd->fkd", _BACK_POINTS, v[f]).reshape(-1, 3)])
        if fresh:
            d_back, target_back, input_face = on_input.query(back)
        else:
            target_back = closest_point_on_triangles(back, *(v0.take(f0[input_face, j], axis=0) for j in range(3)))
            d_back = np.linalg.norm(back - target_back, axis=1)
        nearest = input_face[n:].reshape(len(f), k)[:, 0]  # the input face nearest each face
        if was_ok is None:
            was_ok = np.einsum("ij,ij->i", _cross(v, f), n_input[nearest]) > 0
        rows = np.concatenate(
            [np.repeat(np.arange(m), 3), m + np.arange(n), m + n + np.repeat(np.arange(len(f) * k), 3)]
        )
        cols = np.concatenate([f[face].ravel(), np.arange(n), np.repeat(f, k, axis=0).ravel()])
        vals = np.concatenate([w_fwd.ravel(), np.ones(n), np.tile(_BACK_POINTS, (len(f), 1)).ravel()])
        target = np.vstack([forward, target_back])
        d = np.concatenate([d_fwd, d_back])
        scale = d.mean()
        if not scale > 0:
            break  # already on the input
        weight = (np.maximum(d, 1e-3 * scale) / scale) ** (power - 2.0)
        if fast:
            weight = np.sqrt(weight * previous_weight)
            previous_weight = weight
            weight = weight * np.where(np.arange(len(d)) < m, 1.0, back_scale)
        a = sparse.csr_matrix((vals, (rows, cols)), shape=(len(target), n))
        normal = (a.T @ sparse.diags(weight) @ a).tocsr()
        lam = damping * normal.diagonal().mean()
        rhs = a.T @ (weight[:, None] * target) + lam * v
        x = _solve_spd(normal + lam * sparse.identity(n, format="csr"), rhs, v)
        x[fixed] = v[fixed]
        # keep only moves that flip or squash nothing
        n_old = _cross(v, f)
        len_old = np.linalg.norm(n_old, axis=1)
        for _round in range(100):
            n_new = _cross(x, f)
            turn = np.einsum("ij,ij->i", n_old, n_new)
            bad = ~(turn > min_normal_dot * len_old * np.linalg.norm(n_new, axis=1))
            moved = np.flatnonzero(~bad & was_ok & (x[f] != v[f]).any(axis=(1, 2)))
            if len(moved) and not fast:
                bad[moved[~_input_normal_ok(on_input, n_input, x, f, moved)]] = True
            elif len(moved):
                bad[moved[~(np.einsum("ij,ij->i", n_new[moved], n_input[nearest[moved]]) > 0)]] = True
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
    refine=None,
    method="batched",
    progress=None,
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
        0 returns the plain greedy QEM result; None (default): 3 for "heap"; for
        "batched", 1 from `LARGE_INPUT` input faces on, else 4 (see `_fit_to_input`)
    method : "batched" (default): vectorised rounds of independent collapses and the
        faster fit (``batched_collapse.py``), 12x faster than "heap" on the 235k-face
        bunny and closer to the input there; "heap": the definition, one collapse at a
        time from a priority queue, pure Python
    progress : a progress bar on stderr: True, False, or None (default) for one on
        a terminal once the run has taken a second

    Returns
    -------
    (vertices, faces) compacted: only referenced vertices, re-indexed faces.
    The target may not be reached when every remaining collapse is forbidden.
    """
    v, f = validate_mesh(vertices, faces)
    if target_faces is None:
        target_faces = len(f) // 2 if max_error is None else 0
    if int(target_faces) != target_faces or target_faces < 0:
        raise ValueError(f"target_faces must be a non-negative integer, got {target_faces!r}")
    if max_error is not None and not (float(max_error) >= 0):
        raise ValueError(f"max_error must be a non-negative number, got {max_error!r}")
    if not -1.0 <= float(min_normal_dot) < 1.0:
        raise ValueError("min_normal_dot must lie in [-1, 1)")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}, got {method!r}")
    target_faces = int(target_faces)
    max_error = None if max_error is None else float(max_error)
    edges = unique_edges(f)
    check_manifold(f, len(v), edges)
    large = len(f) >= LARGE_INPUT
    bar = _ProgressBar(len(f), target_faces, progress)
    if method == "heap":
        simplifier = _Simplifier(v, f, bool(preserve_boundary), bool(area_weighted), float(min_normal_dot))
        simplifier.run(target_faces, max_error, bar)
        out_v, out_f, fixed = simplifier.result()
    else:
        input_normals = face_normals(v, f)
        batched = BatchedCollapse(
            v,
            f,
            vertex_quadrics(v, f, bool(area_weighted), input_normals),
            input_normals,
            bool(preserve_boundary),
            float(min_normal_dot),
            edges_and_inverse=edges,
        )
        batched.run(target_faces, max_error, bar)
        out_v, out_f, kept = remove_unreferenced_vertices(*batched.result()[:2])
        fixed = batched.boundary[kept] if preserve_boundary else np.zeros(len(out_v), bool)
    if refine is None:
        refine = 3 if method == "heap" else 1 if large else 4
    if refine and len(out_f) < len(f):
        bar.stage("fitting to the input")
        out_v = _fit_to_input(
            v,
            f,
            out_v,
            out_f,
            fixed,
            int(refine),
            float(min_normal_dot),
            fast=method != "heap",
            input_normals=None if method == "heap" else input_normals,
        )
    bar.close()
    return out_v, out_f


METHODS = ("batched", "heap")
"""The two ways `simplify_qem` collapses edges, fastest first."""

LARGE_INPUT = 50_000
"""Input faces from which the batched fit stops after one iteration, which on the 235k
bunny already beats the heap's three (Hausdorff / mean distance 0.00444 / 0.000481
against 0.00465 / 0.000490; fast-simplification 0.01004 / 0.00087); a second gets the
Hausdorff distance to 0.00376 at the same mean for one more round of closest points
(``python benchmarks/geometry.py qem-speed`` prints both, and the time of each).  Below it the fit costs little, and four
get closer: on the 3,674-face bunny to 366 faces two leave the Hausdorff / mean distance
at 0.1778 / 0.0257, four reach 0.1675 / 0.0251 (fast-simplification: 0.1872 / 0.0302)."""


class _ProgressBar:
    """Faces left on one line of stderr, redrawn at most ten times a second; shown when
    asked for, or (asked nothing) on a terminal once the run has taken a second."""

    def __init__(self, faces, target, enabled=None):
        self.start, self.faces, self.target = time.perf_counter(), faces, target
        self.enabled = enabled if enabled is not None else sys.stderr.isatty()
        self.delay = 0.0 if enabled else 1.0
        self.drawn, self.last, self.note = False, -np.inf, "collapsing"

    def __call__(self, faces_left):
        now = time.perf_counter() - self.start
        if not self.enabled or now < self.delay or now - self.last < 0.1:
            return
        done = (self.faces - faces_left) / max(self.faces - self.target, 1)
        bar = "#" * int(24 * min(done, 1.0))
        sys.stderr.write(
            f"\rsimplify_qem {self.faces} -> {self.target} faces [{bar:<24}] "
            f"{faces_left} left, {self.note}, {now:.1f} s "
        )
        sys.stderr.flush()
        self.drawn, self.last = True, now

    def stage(self, note):
        self.note, self.last = note, -np.inf
        self(self.target)

    def close(self):
        if self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()

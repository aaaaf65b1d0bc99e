"""QEM edge collapse in vectorised rounds of independent collapses: the fast path of
:func:`reference.geometry.simplify_qem` (``method="batched"``).

The definition is the heap loop in ``simplification.py``: collapse the cheapest edge, update
its neighbourhood, repeat.  Two collapses whose neighbourhoods do not touch do not see each
other: neither changes the quadrics, positions, faces or neighbours that the other's cost
and checks read.  So a round here does, with numpy over all edges at once, what the heap
loop does one edge at a time:

1. the cost of every edge's collapse (the heap's formulas, ``qem.py``), kept from round to
   round and recomputed only for the edges at a vertex that moved;
2. the cheapest edges, at most ``fraction`` of the collapses still needed;
3. among them an *independent set in cost order*: an edge is taken when it is the cheapest
   candidate whose endpoints are within one edge of its own (a local minimum of the cost
   over that conflict graph), so no two taken edges share a vertex or a neighbour; then
   ``passes - 1`` more passes over the rest, each kept off the one-rings of the edges
   accepted so far, so that a round's collapses stay at least two edges apart;
4. the heap's checks for each taken edge (link condition, neighbour count, boundary rule,
   flipped, squashed or needle faces, the input normal), which read only its own
   neighbourhood: the faces with a corner at one of its two ends, each of which belongs to
   exactly one taken edge because the edges are independent; those that fail are dropped;
5. all accepted collapses applied at once, cheapest first until the target is reached, and
   the edge list carried over: renamed through the merge, the collapsed edges dropped, the
   two edges that each collapsed face folds into one merged, the costs at the survivors
   recomputed.

Taken edges are independent, so the round equals doing its collapses one after another in
cost order with the heap's checks; what it cannot see is an edge that one collapse of the
round makes cheaper than a later one.  Keeping each round to the cheapest edges keeps that
rare.  On the 235k bunny to 10%, before the fit: mean distance 0.000902 against the heap's
0.000905, Hausdorff distance 0.00433 against 0.00408 (a single worst point, which moves by
+-8% with the sizes of the rounds; ``benchmarks/geometry.py`` prints the row).

Where the time goes there (105k collapses in 57 rounds): about half in the checks and the
new costs, which grow with the collapses, the rest in a few passes over the edges and faces
per round, restricted to those at a candidate's end.  Nothing is sorted over all faces.
"""

from __future__ import annotations

import numpy as np

from shaderlab.geometry.mesh import edge_face_counts, unique_edges
from shaderlab.geometry.qem import NEEDLE_COS, collapse_targets


def _rows(a, index):
    """a[index] for an (N, k) array: numpy 2's take is several times faster at this than
    fancy indexing (measured: 4 ms against 17 ms for 200k faces' corner positions)."""
    return a.take(index, axis=0)


# vectors are stored coordinate by coordinate, (3, K): each formula reads contiguous rows
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a):
    return np.sqrt(_dot(a, a))


class BatchedCollapse:
    """Mutable state of one simplification: positions, quadrics, boundary flags, the
    surviving faces with the normal of the input face each descends from, and the edges
    with the cost of each one's collapse.  Positions, quadrics and normals are stored
    coordinate by coordinate (3, N), (10, N), (3, F): see `qem.collapse_targets`."""

    def __init__(
        self,
        vertices,
        faces,
        quadrics,
        input_normals,
        preserve_boundary,
        min_normal_dot,
        fraction=0.25,
        passes=3,
        edges_and_inverse=None,
    ):
        """edges_and_inverse: `mesh.unique_edges` of the faces, when already at hand."""
        self.n = len(vertices)
        self.pos = np.array(vertices.T, np.float64, order="C")  # a copy, in any layout given
        self.quadric = np.array(quadrics.T, np.float64, order="C")
        self.faces = faces.copy()
        self.input_normal = np.array(input_normals.T, np.float64, order="C")  # column i: faces[i]'s input's
        edges, inverse = unique_edges(faces) if edges_and_inverse is None else edges_and_inverse
        self.boundary = np.zeros(self.n, bool)
        self.boundary[edges[edge_face_counts(faces, inverse, len(edges)) == 1]] = True
        self.preserve_boundary = preserve_boundary
        self.min_normal_dot = min_normal_dot
        self.fraction = fraction
        self.passes = passes
        self.rounds = 0
        self.u, self.v = edges[:, 0].copy(), edges[:, 1].copy()
        self.cost, self.allowed = self.costs(np.arange(len(self.u)))

    # ---- 1. collapse targets ------------------------------------------------------------------
    def targets(self, e):
        """(cost, position, survivor, removed, allowed) of collapsing the edges e."""
        return collapse_targets(self.pos, self.quadric, self.boundary, self.u[e], self.v[e], self.preserve_boundary)

    def costs(self, e):
        cost, _, _, _, allowed = self.targets(e)
        return cost, allowed

    # ---- 3. independent sets ----------------------------------------------------------------
    def local_minima(self, cand, near):
        """Candidates (indices into the edges, in cost order) that are the cheapest candidate
        among all whose endpoints are within one edge of theirs: m1(x) is the cheapest
        candidate at vertex x, m2(x) the cheapest at x or a neighbour (over ``near``, the
        edges between two candidates' endpoints: no other edge can carry a candidate's rank)."""
        u, v = self.u, self.v
        rank = np.arange(len(cand))
        m1 = np.full(self.n, len(cand))
        np.minimum.at(m1, u[cand], rank)
        np.minimum.at(m1, v[cand], rank)
        m2 = m1.copy()
        a, b = u[near], v[near]
        np.minimum.at(m2, a, m1[b])
        np.minimum.at(m2, b, m1[a])
        return rank == np.minimum(m2[u[cand]], m2[v[cand]])

    # ---- 4. the heap's checks, for independent collapses -------------------------------------
    def valid(self, survivor, removed, p, near, near_tri):
        """Which of the independent collapses (removed merged into survivor at p, arrays of
        K, p (3, K)) pass the heap's checks: (ok (K,), the faces around each (F',), their owner (F',),
        the number of faces on each edge (K,)).  ``near``: the faces that may be around one,
        ``near_tri`` their corners."""
        n, k = self.n, len(survivor)
        # the faces around an edge are those with a corner at one of its ends; independent
        # edges share no vertex and no neighbour, so each face has at most one owner
        owner_of = np.full(n, -1)
        owner_of[survivor] = owner_of[removed] = np.arange(k)
        corner_owner = owner_of.take(near_tri)
        owner = np.maximum(np.maximum(corner_owner[:, 0], corner_owner[:, 1]), corner_owner[:, 2])
        mine = np.flatnonzero(owner >= 0)
        around, owner, tri = near[mine], owner[mine], _rows(near_tri, mine)
        end_of = np.zeros(n, np.int64)
        end_of[survivor], end_of[removed] = 1, 2
        end = end_of.take(tri)  # each corner: 1 at u, 2 at v, 0 elsewhere
        moved = end > 0
        ends = end[:, 0] | end[:, 1] | end[:, 2]  # the face's: 1 or 2, or 3 on the edge
        shared = ends == 3
        shared_count = np.bincount(owner[shared], minlength=k)

        # link condition: a vertex w next to both u and v must be opposite the edge in a
        # shared face; the merged vertex keeps at least three neighbours
        side = np.where(shared, 4, ends)  # bits of each other corner: by u, by v, shared
        others = ~moved.ravel()
        w = tri.ravel()[others]
        packed = np.sort((np.repeat(owner, 3)[others] * n + w) * 8 + np.repeat(side, 3)[others])
        key, bits = packed >> 3, packed & 7
        group = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        seen = np.bitwise_or.reduceat(bits, group) if len(group) else np.zeros(0, np.int64)
        edge_of = key[group] // n
        ok = np.ones(k, bool)
        ok[edge_of[seen == 3]] = False  # next to u and to v, in no shared face
        ok &= np.bincount(edge_of, minlength=k) >= 3
        ok &= ~(self.boundary[survivor] & self.boundary[removed] & (shared_count != 1))

        # no surviving face may flip, squash into a needle, or turn from its input face:
        # each face rotated so that its one corner at u or v (which moves to p) comes first
        keep = np.flatnonzero(~shared)
        o = owner[keep]
        first = np.argmax(_rows(moved, keep), axis=1)
        corners, at = _rows(tri, keep).ravel(), 3 * np.arange(len(keep))
        a, b, c = (self.pos.take(corners.take(at + (first + j) % 3), axis=1) for j in range(3))
        q = p.take(o, axis=1)
        e1, e2 = b - q, c - q  # the edges at the moved corner
        n0, n1 = _cross(b - a, c - a), _cross(e1, e2)
        good = _dot(n0, n1) > self.min_normal_dot * _norm(n0) * _norm(n1)
        good &= _dot(self.input_normal.take(around[keep], axis=1), n1) > 0.0
        l1, l2 = _norm(e1), _norm(e2)
        with np.errstate(divide="ignore", invalid="ignore"):
            cos = np.where((l1 == 0) | (l2 == 0), 1.0, np.abs(_dot(e1, e2)) / (l1 * l2))
        good &= ~(cos > NEEDLE_COS)
        ok[o[~good]] = False
        return ok, around, owner, shared_count

    # ---- one round ---------------------------------------------------------------------------
    def round(self, target_faces, max_error, boost):
        """One round; returns the number of collapses made (0: none possible among the
        candidates looked at) and whether every allowed edge was looked at."""
        self.rounds += 1
        u, v, cost = self.u, self.v, self.cost
        allowed = self.allowed if max_error is None else self.allowed & (cost <= max_error)
        cand = np.flatnonzero(allowed)
        limit = max(int(boost * self.fraction * (len(self.faces) - target_faces) / 2), 16)
        exhausted = len(cand) <= limit
        if not exhausted:
            cand = cand[np.argpartition(cost[cand], limit)[:limit]]
        cand = cand[np.argsort(cost[cand])]  # ties in any fixed order: the ranks differ

        # what the candidates can reach, once for the round: the edges between two of their
        # endpoints (all that local minima compare) and the faces at their endpoints
        at_cand = np.zeros(self.n, bool)
        at_cand[u[cand]] = at_cand[v[cand]] = True
        near_edges = np.flatnonzero(at_cand.take(u) & at_cand.take(v))
        corner = at_cand.take(self.faces)
        near_faces = np.flatnonzero(corner[:, 0] | corner[:, 1] | corner[:, 2])
        near_tri = _rows(self.faces, near_faces)

        accepted = []  # (edges, survivors, removed, positions, faces on each)
        blocked = np.zeros(self.n, bool)  # the one-rings of the accepted collapses
        passes = 0
        while passes < self.passes or not accepted:  # until one is taken
            passes += 1
            cand = cand[~blocked[u[cand]] & ~blocked[v[cand]]]
            if not len(cand):
                break
            minima = self.local_minima(cand, near_edges)
            e, cand = cand[minima], cand[~minima]
            _, p, survivor, removed, _ = self.targets(e)
            ok, around, owner, shared_count = self.valid(survivor, removed, p, near_faces, near_tri)
            if ok.any():
                accepted.append((e[ok], survivor[ok], removed[ok], p[:, ok], shared_count[ok]))
            blocked[_rows(self.faces, around[ok[owner]]).ravel()] = True
        if not accepted:
            return 0, exhausted
        e, survivor, removed, p, removes = (np.concatenate(column, axis=-1) for column in zip(*accepted))
        order = np.argsort(cost[e])
        faces_before = len(self.faces) - np.concatenate([[0], np.cumsum(removes[order])[:-1]])
        take = order[faces_before > target_faces]
        self.apply(survivor[take], removed[take], p[:, take])
        return len(take), exhausted

    # ---- 5. apply ------------------------------------------------------------------------------
    def apply(self, survivor, removed, p):
        """Merge each removed vertex into its survivor, placed at p (3, K); carry the edges over."""
        self.pos[:, survivor] = p
        self.quadric[:, survivor] += self.quadric.take(removed, axis=1)
        self.boundary[survivor] |= self.boundary[removed]
        merged = np.arange(self.n)
        merged[removed] = survivor
        faces = merged.take(self.faces)
        alive = np.flatnonzero(
            (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
        )
        self.faces, self.input_normal = _rows(faces, alive), self.input_normal.take(alive, axis=1)

        # the edges: renamed, the collapsed ones dropped; at a survivor, the edges (r, w) and
        # (s, w) of a collapsed face become one, and every edge's cost is recomputed
        u, v = merged.take(self.u), merged.take(self.v)
        changed = np.zeros(self.n, bool)
        changed[survivor] = True
        touched = changed.take(u) | changed.take(v)
        stale = np.flatnonzero(touched & (u != v))
        lo, hi = np.minimum(u[stale], v[stale]), np.maximum(u[stale], v[stale])
        key = lo * self.n + hi
        order = np.argsort(key)
        first = order[np.flatnonzero(np.diff(key[order], prepend=-1))]  # one of each pair
        renew = np.zeros(len(u), bool)
        renew[stale[first]] = True
        u[stale[first]], v[stale[first]] = lo[first], hi[first]
        keep = np.flatnonzero(renew | ~touched)  # once for the four arrays that follow it
        self.u, self.v, renew = u.take(keep), v.take(keep), np.flatnonzero(renew.take(keep))
        self.cost, self.allowed = self.cost.take(keep), self.allowed.take(keep)
        self.cost[renew], self.allowed[renew] = self.costs(renew)

    def run(self, target_faces, max_error, progress=None):
        boost = 1.0
        while len(self.faces) > target_faces:
            made, exhausted = self.round(target_faces, max_error, boost)
            if progress is not None:
                progress(len(self.faces))
            if made:
                boost = 1.0
            elif exhausted:
                break  # every remaining collapse is forbidden
            else:
                boost *= 4  # look further down the cost order

    def result(self):
        return np.ascontiguousarray(self.pos.T), self.faces, self.boundary

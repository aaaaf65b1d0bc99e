"""QEM edge collapse in vectorised rounds of independent collapses: the fast path of
:func:`reference.geometry.simplify_qem` (``method="batched"``).

The definition is the heap loop in ``simplification.py``: collapse the cheapest edge, update
its neighbourhood, repeat.  Two collapses whose neighbourhoods do not touch do not see each
other: neither changes the quadrics, positions, faces or neighbours that the other's cost
and checks read.  So a round here does, with numpy over all edges at once, what the heap
loop does one edge at a time:

1. the edges of the current mesh, and the cost and position of each collapse (the same
   formulas as the heap's, evaluated only for edges next to a vertex that changed);
2. the cheapest edges, at most about ``fraction`` of the collapses still needed;
3. among them an *independent set in cost order*: an edge is taken when it is the cheapest
   candidate whose endpoints are at least two edges away from every edge already taken
   (local minima of the cost over that conflict graph, a few passes);
4. the heap's checks for each taken edge (link condition, neighbour count, boundary rule,
   flipped, squashed or needle faces, the input normal), which read only its own
   neighbourhood; those that fail are dropped;
5. all accepted collapses applied at once, cheapest first until the target is reached.

Taken edges are independent, so the round equals doing its collapses one after another in
cost order with the heap's checks; what it cannot see is an edge that one collapse of the
round makes cheaper than a later one.  Keeping each round to the cheapest edges and
blocking the two-ring of each taken edge for the later passes keeps that rare (measured in
``benchmarks/geometry.py``: the same distances as the heap's, within sampling noise).
"""

from __future__ import annotations

import numpy as np

from .mesh import boundary_vertices

from .qem import NEEDLE_COS, collapse_targets


def _edges(faces, n):
    """Unique edges (lo, hi) of the faces, as sorted keys lo·n + hi, and each one's face count."""
    a, b = faces, faces[:, [1, 2, 0]]
    keys = np.sort((np.minimum(a, b) * n + np.maximum(a, b)).ravel())
    first = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    return keys[first], np.diff(np.r_[first, len(keys)])


def _cross(a, b):
    return np.column_stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]])


def _norm(a):
    return np.sqrt((a * a).sum(axis=1))


class BatchedCollapse:
    """Mutable state of one simplification: positions, quadrics, boundary flags, the
    surviving faces with their input index (for the input-normal check)."""

    def __init__(self, vertices, faces, quadrics, input_normals, preserve_boundary, min_normal_dot,
                 fraction=0.25, passes=2):
        self.n = len(vertices)
        self.pos = vertices.copy()
        self.quadric = quadrics.copy()
        self.faces = faces.copy()
        self.face_index = np.arange(len(faces))
        self.input_normal = input_normals
        self.boundary = boundary_vertices(faces, self.n).copy()
        self.preserve_boundary = preserve_boundary
        self.min_normal_dot = min_normal_dot
        self.fraction = fraction
        self.passes = passes
        self.rounds = 0
        self._cache = None           # the previous round's edge keys and collapse targets
        self._changed = np.ones(self.n, bool)

    # ---- 1. edges and their collapse targets ------------------------------------------------
    def edge_targets(self):
        """(edges u, v, face counts, cost, position, survivor, removed, allowed) for all edges,
        reusing last round's targets of edges whose endpoints did not change."""
        n = self.n
        keys, count = _edges(self.faces, n)
        u, v = keys // n, keys % n
        cost = np.empty(len(keys))
        p = np.empty((len(keys), 3))
        survivor, removed = np.empty(len(keys), np.int64), np.empty(len(keys), np.int64)
        allowed = np.empty(len(keys), bool)
        stale = self._changed[u] | self._changed[v]
        if self._cache is not None:
            old_keys, old = self._cache
            keep = np.flatnonzero(~stale)
            at = np.searchsorted(old_keys, keys[keep])
            for a, b in zip((cost, p, survivor, removed, allowed), old):
                a[keep] = b[at]
        s = np.flatnonzero(stale)
        c, q, su, sv, ok = collapse_targets(self.pos, self.quadric, self.boundary, u[s], v[s],
                                            self.preserve_boundary)
        cost[s], p[s], survivor[s], removed[s], allowed[s] = c, q, su, sv, ok
        self._cache = keys, (cost, p, survivor, removed, allowed)
        return u, v, count, cost, p, survivor, removed, allowed

    # ---- 3. independent sets ----------------------------------------------------------------
    def local_minima(self, cand, u, v):
        """Candidates (indices into the edges, in cost order) that are the cheapest candidate
        among all whose endpoints are within one edge of theirs: m1(x) is the cheapest
        candidate at vertex x, m2(x) the cheapest at x or a neighbour."""
        rank = np.arange(len(cand))
        m1 = np.full(self.n, len(cand))
        np.minimum.at(m1, u[cand], rank)
        np.minimum.at(m1, v[cand], rank)
        m2 = m1.copy()
        np.minimum.at(m2, u, m1[v])
        np.minimum.at(m2, v, m1[u])
        return rank == np.minimum(m2[u[cand]], m2[v[cand]])

    # ---- 4. the heap's checks, for independent collapses -------------------------------------
    def valid(self, survivor, removed, p, shared_count, fans):
        """Which independent collapses (removed merged into survivor at p) pass the heap's
        checks, and the faces around each (for blocking): (ok (K,), faces (F',), owner (F',)).
        fans: (faces grouped by vertex, start of each vertex's group)."""
        n, k = self.n, len(survivor)
        grouped, start = fans
        around, owner = [], []
        for end in (survivor, removed):
            size = start[end + 1] - start[end]
            first = np.repeat(start[end] - np.cumsum(size) + size, size)
            around.append(grouped[first + np.arange(size.sum())])
            owner.append(np.repeat(np.arange(k), size))
        around, owner = np.concatenate(around), np.concatenate(owner)
        tri = self.faces[around]
        moved = (tri == survivor[owner, None]) | (tri == removed[owner, None])
        twice = moved.sum(axis=1) == 2                 # the faces on the edge, listed at both ends
        listed_at_removed = np.arange(len(around)) >= len(around) - (start[removed + 1] - start[removed]).sum()
        keep_row = ~(twice & listed_at_removed)
        around, owner, tri, moved = around[keep_row], owner[keep_row], tri[keep_row], moved[keep_row]
        shared = moved.sum(axis=1) == 2                # the faces on the collapsed edge

        # link condition: a vertex w next to both u and v must be opposite the edge in a
        # shared face; the merged vertex keeps at least three neighbours
        first_moved = tri[np.arange(len(tri)), np.argmax(moved, axis=1)]
        side = np.where(shared, 4, np.where(first_moved == survivor[owner], 1, 2))
        others = ~moved.ravel()
        w = tri.ravel()[others]
        e = np.repeat(owner, 3)[others]
        packed = np.sort((e * n + w) * 8 + np.repeat(side, 3)[others])
        key, bits = packed >> 3, packed & 7
        group = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        seen = np.bitwise_or.reduceat(bits, group) if len(group) else np.zeros(0, np.int64)
        edge_of = key[group] // n
        ok = np.ones(k, bool)
        ok[edge_of[seen == 3]] = False                 # next to u and to v, in no shared face
        ok &= np.bincount(edge_of, minlength=k) >= 3
        ok &= ~(self.boundary[survivor] & self.boundary[removed] & (shared_count != 1))

        # no surviving face may flip, squash into a needle, or turn from its input face
        keep = ~shared
        t, o, mv = tri[keep], owner[keep], moved[keep]
        before = self.pos[t]
        after = np.where(mv[..., None], p[o][:, None, :], before)
        n0 = _cross(before[:, 1] - before[:, 0], before[:, 2] - before[:, 0])
        n1 = _cross(after[:, 1] - after[:, 0], after[:, 2] - after[:, 0])
        good = (n0 * n1).sum(axis=1) > self.min_normal_dot * _norm(n0) * _norm(n1)
        good &= (self.input_normal[self.face_index[around[keep]]] * n1).sum(axis=1) > 0.0
        c = np.argmax(mv, axis=1)
        rows = np.arange(len(t))
        at = after[rows, c]
        e1, e2 = after[rows, (c + 1) % 3] - at, after[rows, (c + 2) % 3] - at
        l1, l2 = _norm(e1), _norm(e2)
        with np.errstate(divide="ignore", invalid="ignore"):
            cos = np.where((l1 == 0) | (l2 == 0), 1.0, np.abs((e1 * e2).sum(axis=1)) / (l1 * l2))
        good &= ~(cos > NEEDLE_COS)
        ok[o[~good]] = False
        return ok, around, owner

    # ---- one round ---------------------------------------------------------------------------
    def round(self, target_faces, max_error, boost):
        """One round; returns the number of collapses made (0: none possible among the
        candidates looked at)."""
        self.rounds += 1
        u, v, count, cost, p, survivor, removed, allowed = self.edge_targets()
        if max_error is not None:
            allowed = allowed & (cost <= max_error)
        cand = np.flatnonzero(allowed)
        limit = max(int(boost * self.fraction * (len(self.faces) - target_faces) / 2), 16)
        exhausted = len(cand) <= limit
        if not exhausted:
            cand = cand[np.argpartition(cost[cand], limit)[:limit]]
        cand = cand[np.argsort(cost[cand], kind="stable")]

        taken = []
        blocked = np.zeros(self.n, bool)           # within two edges of a taken collapse
        m = len(self.faces)
        packed = np.sort((self.faces * m + np.arange(m)[:, None]).ravel())    # corners by vertex
        fans = packed % m, np.searchsorted(packed, np.arange(self.n + 1) * m)
        passes = 0
        while passes < self.passes or not any(len(e) for e in taken):   # until one is taken
            passes += 1
            cand = cand[~blocked[u[cand]] & ~blocked[v[cand]]]
            if not len(cand):
                break
            minima = self.local_minima(cand, u, v)
            e, cand = cand[minima], cand[~minima]
            ok, around, owner = self.valid(survivor[e], removed[e], p[e], count[e], fans)
            taken.append(e[ok])
            ring = np.zeros(self.n, bool)          # the one-ring of the accepted ones ...
            ring[self.faces[around[ok[owner]]].ravel()] = True
            blocked |= ring
            blocked[u[ring[u]]] = blocked[v[ring[u]]] = True    # ... grown by one edge
            blocked[u[ring[v]]] = blocked[v[ring[v]]] = True
        taken = np.concatenate(taken) if taken else np.zeros(0, np.int64)
        if not len(taken):
            return 0, exhausted
        taken = taken[np.argsort(cost[taken], kind="stable")]
        faces_before = len(self.faces) - np.concatenate([[0], np.cumsum(count[taken])[:-1]])
        taken = taken[faces_before > target_faces]
        self.apply(survivor[taken], removed[taken], p[taken])
        return len(taken), exhausted

    # ---- 5. apply ------------------------------------------------------------------------------
    def apply(self, survivor, removed, p):
        self.pos[survivor] = p
        self.quadric[survivor] += self.quadric[removed]
        self.boundary[survivor] |= self.boundary[removed]
        merged = np.arange(self.n)
        merged[removed] = survivor
        faces = merged[self.faces]
        alive = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
        self.faces, self.face_index = faces[alive], self.face_index[alive]
        self._changed = np.zeros(self.n, bool)
        self._changed[survivor] = True

    def run(self, target_faces, max_error, progress=None):
        boost = 1.0
        while len(self.faces) > target_faces:
            made, exhausted = self.round(target_faces, max_error, boost)
            if progress is not None:
                progress(len(self.faces))
            if made:
                boost = 1.0
            elif exhausted:
                break                          # every remaining collapse is forbidden
            else:
                boost *= 4                     # look further down the cost order

    def result(self):
        return self.pos, self.faces, self.boundary

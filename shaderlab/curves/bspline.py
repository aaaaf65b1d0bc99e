"""B-spline curves: n control points P_0 … P_n−1, degree p, and a non-decreasing knot
vector t_0 … t_n+p (n + p + 1 knots):

    C(t) = Σ_i N_i,p(t) P_i,   t in [t_p, t_n]   (the domain where the basis sums to one)

with the Cox–de Boor recursion

    N_i,0(t) = 1 if t_i <= t < t_i+1 else 0
    N_i,p(t) = (t − t_i) / (t_i+p − t_i) · N_i,p−1(t) + (t_i+p+1 − t) / (t_i+p+1 − t_i+1) · N_i+1,p−1(t)

(0/0 taken as 0). At the right end of the domain, t = t_n, the last non-empty span is
used, so the curve is closed on both sides as scipy's BSpline is.

Two evaluators that must agree: de Boor's algorithm (repeated affine combinations within
the span, the geometric construction) and the basis-function sum. Knot vectors: uniform
(the curve spans the middle of the control polygon), open-uniform or clamped (end knots
repeated p + 1 times: the curve starts at P_0 and ends at P_n−1) or any non-decreasing
sequence. Knot insertion (Boehm), derivatives, splitting into Bézier segments and global
interpolation through points complete the toolkit.
"""

from __future__ import annotations

import numpy as np

from shaderlab.curves._checks import control_points, parameters

# --- Knot vectors ------------------------------------------------------------------------------


def uniform_knots(count: int, degree: int) -> np.ndarray:
    """Equally spaced knots for `count` control points, scaled so the domain [t_p, t_n]
    is [0, 1]: t_k = (k − p) / (n − p)."""
    _check_count(count, degree)
    k = np.arange(count + degree + 1, dtype=np.float64)
    return (k - degree) / (count - degree)


def open_uniform_knots(count: int, degree: int) -> np.ndarray:
    """Clamped knots on [0, 1]: p + 1 zeros, equally spaced interior knots, p + 1 ones."""
    _check_count(count, degree)
    interior = np.linspace(0.0, 1.0, count - degree + 1)[1:-1]
    return np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])


def _check_count(count: int, degree: int):
    if degree < 0 or count < degree + 1:
        raise ValueError(f"a degree-{degree} B-spline needs at least {degree + 1} control points, got {count}")


def check_knots(knots, count: int, degree: int) -> np.ndarray:
    """The knot vector as float64, or ValueError: n + p + 1 finite, non-decreasing knots
    with a domain of positive length."""
    _check_count(count, degree)
    t = np.asarray(knots, dtype=np.float64)
    if t.ndim != 1 or len(t) != count + degree + 1:
        raise ValueError(
            f"{count} control points of degree {degree} need {count + degree + 1} knots, "
            f"got {t.shape[0] if t.ndim == 1 else np.shape(knots)}"
        )
    if not np.all(np.isfinite(t)):
        raise ValueError("knots must be finite")
    if np.any(np.diff(t) < 0):
        raise ValueError(f"knots must be non-decreasing, got {t.tolist()}")
    if not t[count] > t[degree]:
        raise ValueError(f"the domain [t_p, t_n] = [{t[degree]}, {t[count]}] is empty")
    return t


def domain(knots, degree: int) -> tuple:
    """(t_p, t_n): where the curve is defined."""
    t = np.asarray(knots, dtype=np.float64)
    return float(t[degree]), float(t[len(t) - degree - 1])


def find_span(knots: np.ndarray, degree: int, t: np.ndarray) -> np.ndarray:
    """For each t the index k in p … n − 1 with t_k <= t < t_k+1; at t = t_n the last
    span of positive length. t must lie in the domain."""
    n = len(knots) - degree - 1
    lo, hi = knots[degree], knots[n]
    if np.any((t < lo) | (t > hi)):
        bad = t[(t < lo) | (t > hi)].ravel()[0]
        raise ValueError(f"t = {bad} is outside the B-spline's domain [{lo}, {hi}]")
    k = np.searchsorted(knots, t, side="right") - 1
    last = np.searchsorted(knots, hi, side="left") - 1  # the last span with t_k < t_n
    return np.clip(k, degree, last)


# --- Evaluation --------------------------------------------------------------------------------


def basis_functions(knots, degree: int, t) -> np.ndarray:
    """N_i,p(t) for every i by the Cox–de Boor recursion: shape t.shape + (n,), each row
    summing to one inside the domain."""
    knots = np.asarray(knots, dtype=np.float64)
    t = parameters(t)
    n = len(knots) - degree - 1
    span = find_span(knots, degree, t)
    # Degree 0: the indicator of the span t is in (the right end included in the last span).
    N = (np.arange(len(knots) - 1) == span[..., None]).astype(np.float64)
    for q in range(1, degree + 1):
        left = knots[: len(knots) - q - 1]  # t_i
        right = knots[q : len(knots) - 1]  # t_i+q
        right1 = knots[q + 1 :]  # t_i+q+1
        left1 = knots[1 : len(knots) - q]  # t_i+1
        a = _ratio(t[..., None] - left, right - left)
        b = _ratio(right1 - t[..., None], right1 - left1)
        N = a * N[..., :-1] + b * N[..., 1:]
    return N[..., :n]


def _ratio(num, den):
    """num / den with 0/0 (a repeated knot) taken as 0."""
    den = np.broadcast_to(den, np.broadcast(num, den).shape)
    return np.divide(num, den, out=np.zeros(den.shape), where=den != 0)


def bspline_basis_sum(control, knots, degree: int, t) -> np.ndarray:
    """C(t) = Σ_i N_i,p(t) P_i by the basis functions."""
    p = control_points(control, minimum=degree + 1)
    knots = check_knots(knots, len(p), degree)
    return basis_functions(knots, degree, t) @ p


def de_boor(control, knots, degree: int, t) -> np.ndarray:
    """C(t) by de Boor's algorithm: in the span k that holds t, start from P_k−p … P_k and
    for r = 1 … p replace d_j by (1 − α) d_j−1 + α d_j with
    α = (t − t_j) / (t_j+p+1−r − t_j), j = k … k − p + r."""
    p_ = control_points(control, minimum=degree + 1)
    knots = check_knots(knots, len(p_), degree)
    t = parameters(t)
    k = find_span(knots, degree, t)
    offsets = np.arange(degree + 1)
    d = p_[k[..., None] - degree + offsets]  # t.shape + (p + 1, dim)
    for r in range(1, degree + 1):
        j = k[..., None] - degree + offsets[r:]  # indices of the points that change
        alpha = (t[..., None] - knots[j]) / (knots[j + degree + 1 - r] - knots[j])
        d = d.copy()
        d[..., r:, :] = (1 - alpha[..., None]) * d[..., r - 1 : -1, :] + alpha[..., None] * d[..., r:, :]
    return d[..., degree, :]


# --- Knot insertion, derivatives, Bézier segments ------------------------------------------------


def insert_knot(control, knots, degree: int, t: float, times: int = 1):
    """Boehm's algorithm: the same curve with the knot t inserted `times` times:
    (control', knots'), one more control point per insertion. In the span k holding t,
    Q_i = (1 − a_i) P_i−1 + a_i P_i with a_i = (t − t_i) / (t_i+p − t_i) for
    i = k − p + 1 … k; the points before keep their place, the points after shift by one."""
    p = control_points(control, minimum=degree + 1)
    knots = check_knots(knots, len(p), degree)
    lo, hi = domain(knots, degree)
    if not lo <= t <= hi:
        raise ValueError(f"insert_knot: t = {t} is outside the domain [{lo}, {hi}]")
    for _ in range(times):
        multiplicity = int(np.sum(knots == t))
        if multiplicity >= degree + 1 or (multiplicity >= degree and lo < t < hi):
            raise ValueError(
                f"insert_knot: t = {t} already has multiplicity {multiplicity}; "
                f"a degree-{degree} curve allows at most {degree} inside the domain"
            )
        k = int(find_span(knots, degree, np.asarray(t, np.float64)))
        q = np.empty((len(p) + 1, p.shape[1]))
        q[: k - degree + 1] = p[: k - degree + 1]
        q[k + 1 :] = p[k:]
        for i in range(k - degree + 1, k + 1):
            a = (t - knots[i]) / (knots[i + degree] - knots[i])
            q[i] = (1 - a) * p[i - 1] + a * p[i]
        p, knots = q, np.insert(knots, k + 1, t)
    return p, knots


def derivative(control, knots, degree: int):
    """The derivative curve C'(t): degree p − 1 with control points
    Q_i = p (P_i+1 − P_i) / (t_i+p+1 − t_i+1) and the knots without their two ends.
    Returns (control', knots', degree − 1)."""
    p = control_points(control, minimum=degree + 1)
    knots = check_knots(knots, len(p), degree)
    if degree == 0:
        return np.zeros_like(p), knots, 0
    span = knots[degree + 1 : degree + len(p)] - knots[1 : len(p)]
    q = degree * _ratio(np.diff(p, axis=0), span[:, None])
    return q, knots[1:-1], degree - 1


def bspline_derivative(control, knots, degree: int, t, order: int = 1) -> np.ndarray:
    """d^k C / dt^k at t (zero when k exceeds the degree)."""
    for _ in range(order):
        control, knots, degree = derivative(control, knots, degree)
    return de_boor(control, knots, degree, t)


def to_bezier(control, knots, degree: int) -> np.ndarray:
    """The curve's polynomial pieces as Bézier curves, (segments, p + 1, dim): clamp the
    domain ends and raise every interior knot to multiplicity p by knot insertion; the
    control points of each span are then its Bézier control points."""
    p = control_points(control, minimum=degree + 1)
    knots = check_knots(knots, len(p), degree)
    lo, hi = domain(knots, degree)
    for value in np.unique(knots[(knots >= lo) & (knots <= hi)]):
        wanted = degree if lo < value < hi else degree + 1
        missing = wanted - int(np.sum(knots == value))
        if missing > 0:
            p, knots = insert_knot(p, knots, degree, float(value), missing)
    # Drop what lies outside the clamped domain, then cut into spans of p + 1 points.
    first = int(np.searchsorted(knots, lo, side="left"))
    n_spans = len(np.unique(knots[(knots >= lo) & (knots <= hi)])) - 1
    p = p[first : first + degree * n_spans + 1]
    return np.stack([p[s * degree : s * degree + degree + 1] for s in range(n_spans)])


# --- Interpolation -----------------------------------------------------------------------------


def chord_parameters(points) -> np.ndarray:
    """Parameters for interpolation, proportional to cumulative chord length, on [0, 1]."""
    q = control_points(points, "points", minimum=2)
    d = np.linalg.norm(np.diff(q, axis=0), axis=1)
    if np.any(d == 0):
        raise ValueError("chord_parameters: consecutive points coincide; remove duplicates")
    u = np.concatenate([[0.0], np.cumsum(d)])
    return u / u[-1]


def averaged_knots(parameters_: np.ndarray, degree: int) -> np.ndarray:
    """Knots by averaging the parameters (Piegl and Tiller, eq. 9.8): clamped ends and
    interior knots t_j+p = (1/p) Σ_{i=j}^{j+p−1} u_i, j = 1 … n − p − 1."""
    u = np.asarray(parameters_, dtype=np.float64)
    n = len(u)
    interior = [u[j : j + degree].mean() for j in range(1, n - degree)]
    return np.concatenate([np.full(degree + 1, u[0]), interior, np.full(degree + 1, u[-1])])


def not_a_knot_knots(parameters_: np.ndarray, degree: int) -> np.ndarray:
    """Not-a-knot knots for odd degree (what scipy's make_interp_spline uses by default):
    the interior parameters, less (p − 1)/2 at each end, with clamped ends."""
    if degree % 2 != 1:
        raise ValueError("not-a-knot knots need an odd degree")
    u = np.asarray(parameters_, dtype=np.float64)
    m = (degree - 1) // 2
    return np.concatenate([np.full(degree + 1, u[0]), u[m + 1 : len(u) - m - 1], np.full(degree + 1, u[-1])])


def interpolate(points, degree: int = 3, parameters_=None, knots="averaging"):
    """The degree-p B-spline through `points` at `parameters_` (default: chord length):
    solve Σ_i N_i,p(u_k) P_i = Q_k for the control points. knots: "averaging" (Piegl and
    Tiller), "not-a-knot" (odd degree) or an explicit vector. Returns (control, knots)."""
    q = control_points(points, "points", minimum=degree + 1)
    u = chord_parameters(q) if parameters_ is None else parameters(parameters_, "parameters")
    if u.shape != (len(q),) or np.any(np.diff(u) <= 0):
        raise ValueError(f"interpolate: parameters must be {len(q)} increasing values")
    if isinstance(knots, str):
        makers = {"averaging": averaged_knots, "not-a-knot": not_a_knot_knots}
        if knots not in makers:
            raise ValueError(f"interpolate: knots must be one of {', '.join(makers)} or an array, got {knots!r}")
        knots = makers[knots](u, degree)
    knots = check_knots(knots, len(q), degree)
    N = basis_functions(knots, degree, u)
    try:
        control = np.linalg.solve(N, q)
    except np.linalg.LinAlgError:
        raise ValueError(
            "interpolate: the collocation matrix is singular (Schoenberg-Whitney "
            "fails: each basis function must be non-zero at some parameter)"
        ) from None
    return control, knots

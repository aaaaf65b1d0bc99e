"""Geometry benchmarks: Loop subdivision, QEM simplification, marching cubes.

Each of our routines runs beside a reference implementation in the same process:
trimesh.remesh.subdivide_loop, fast_simplification.simplify and
skimage.measure.marching_cubes (benchmark-only dependencies).

    python benchmarks/geometry.py          # from the repository root
    python benchmarks/geometry.py qem      # only some of: loop, qem, qem-speed, marching-cubes

``qem-speed`` leaves out the heap loop (25-60 s) and times the default path against
fast_simplification on the 235k bunny several times, alternating, for a median of each and
the ratio within each run (the machine is shared: compare within a run).
"""

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import machine_line  # noqa: E402

from shaderlab.data import BUNNY  # noqa: E402
from shaderlab.geometry import (  # noqa: E402
    euler_characteristic,
    evaluate_on_grid,
    face_flip_count,
    is_watertight,
    loop_subdivide,
    marching_cubes,
    sdf_sphere,
    simplify_qem,
    surface_distances,
)


def read_bunny():
    """The bunny as float64 vertices and int64 faces, through the project's own reader."""
    from shaderlab.io.meshio import read_mesh

    data = read_mesh(BUNNY)
    return data.positions.astype(np.float64), data.faces.astype(np.int64)


def best_time(fn, repeat):
    """Best wall time of ``repeat`` runs, and the last result."""
    best, result = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def bench_loop(v, f):
    import trimesh

    print("\nLoop subdivision (bunny, Loop weights), output faces per second, best of 3")
    print(
        f"  {'levels':>6s} {'out faces':>10s} {'ours s':>8s} {'trimesh s':>10s} "
        f"{'ours faces/s':>13s} {'trimesh faces/s':>16s} {'speed-up':>9s}"
    )
    for levels in (1, 2, 3):
        t_ours, (V, F) = best_time(lambda: loop_subdivide(v, f, levels), 3)
        t_ref, (Vt, Ft) = best_time(lambda: trimesh.remesh.subdivide_loop(v, f, iterations=levels), 3)
        assert len(F) == len(Ft)
        print(
            f"  {levels:6d} {len(F):10d} {t_ours:8.3f} {t_ref:10.3f} {len(F) / t_ours:13.3e} "
            f"{len(Ft) / t_ref:16.3e} {t_ref / t_ours:8.2f}x"
        )


def qem_rows(V0, F0, target, n_samples):
    """The definition (the heap loop), the batched rounds (the default) and
    fast_simplification at the same face count, one run each: one row each (and each of
    ours without its fit, refine=0: the collapses alone), then the speed-up of the batched
    rounds over the definition in wall time and in CPU time (the steadier of the two on a
    machine shared with other jobs)."""
    import fast_simplification

    def timed(fn):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        return time.perf_counter() - t0, time.process_time() - c0, result

    load = os.getloadavg()[0]
    t_heap, c_heap, (Vh, Fh) = timed(lambda: simplify_qem(V0, F0, target_faces=target, method="heap", progress=False))
    t_ours, c_ours, (V, F) = timed(lambda: simplify_qem(V0, F0, target_faces=target, progress=False))
    t_hplain, c_hplain, (Vhp, Fhp) = timed(
        lambda: simplify_qem(V0, F0, target_faces=target, method="heap", refine=0, progress=False)
    )
    t_plain, c_plain, (Vp, Fp) = timed(lambda: simplify_qem(V0, F0, target_faces=target, refine=0, progress=False))
    t_ref, c_ref, (Vr, Fr) = timed(
        lambda: fast_simplification.simplify(V0.astype(np.float32), F0.astype(np.int32), target_count=len(F))
    )
    Vr, Fr = Vr.astype(np.float64), Fr.astype(np.int64)
    rows = []
    for name, vv, ff, t, c in (
        ("heap (definition)", Vh, Fh, t_heap, c_heap),
        ("batched (default)", V, F, t_ours, c_ours),
        ("  heap, refine=0", Vhp, Fhp, t_hplain, c_hplain),
        ("  batched, refine=0", Vp, Fp, t_plain, c_plain),
        ("fast_simplification", Vr, Fr, t_ref, c_ref),
    ):
        d = surface_distances(V0, F0, vv, ff, n_samples=n_samples, seed=0)
        rows.append(
            (name, len(ff), t, c, d["hausdorff"], d["mean"], face_flip_count(V0, F0, vv, ff), is_watertight(ff))
        )
    print(
        f"  {'':20s} {'faces':>7s} {'wall s':>8s} {'cpu s':>8s} {'hausdorff':>10s} "
        f"{'mean dist':>10s} {'flips':>6s} {'closed':>7s}"
    )
    for name, nf, t, c, h, m, flips, closed in rows:
        print(f"  {name:20s} {nf:7d} {t:8.2f} {c:8.2f} {h:10.6f} {m:10.7f} {flips:6d} {str(closed):>7s}")
    print(
        f"  batched / heap: {t_heap / t_ours:.1f}x faster in wall time, {c_heap / c_ours:.1f}x in CPU time; "
        f"Hausdorff {rows[1][4] / rows[0][4]:.3f}, mean distance {rows[1][5] / rows[0][5]:.3f} of the definition's "
        f"(load average {load:.1f} before, {os.getloadavg()[0]:.1f} after)"
    )
    print(
        f"  the collapses alone (refine=0), batched / heap: Hausdorff {rows[3][4] / rows[2][4]:.3f}, "
        f"mean distance {rows[3][5] / rows[2][5]:.3f}"
    )


def bench_qem(v, f):
    print(f"\nQEM simplification: bunny, {len(f)} -> {len(f) // 10} faces (one run each)")
    qem_rows(v, f, len(f) // 10, n_samples=50000)
    print("  (distances: two-sided, 50k area-weighted samples per side + vertices, exact point-triangle)")
    V0, F0 = loop_subdivide(v, f, 3)
    target = len(F0) // 10
    print(f"\nQEM simplification: Loop-subdivided bunny x3, {len(F0)} -> {target} faces (one run each)")
    qem_rows(V0, F0, target, n_samples=20000)
    print("  (distances: two-sided, 20k area-weighted samples per side + vertices, exact point-triangle)")


def bench_qem_speed(v, f, runs=5):
    """The default path and fast_simplification on the Loop-subdivided bunny x3 to 10%,
    alternating ``runs`` times: each run's wall and CPU times and their ratio, the medians,
    and the distances of both results (those of every run are the same: both are
    deterministic)."""
    import fast_simplification

    V0, F0 = loop_subdivide(v, f, 3)
    target = len(F0) // 10
    print(f"\nQEM speed: Loop-subdivided bunny x3, {len(F0)} -> {target} faces, {runs} runs, alternating")
    print(
        f"  {'run':>4s} {'ours s':>8s} {'fast_s. s':>10s} {'ratio':>7s} {'ours cpu':>9s} {'fast_s. cpu':>12s} {'ratio':>7s} {'load':>5s}"
    )
    rows = []
    for run in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        V, F = simplify_qem(V0, F0, target_faces=target, progress=False)
        t1, c1 = time.perf_counter(), time.process_time()
        Vr, Fr = fast_simplification.simplify(V0.astype(np.float32), F0.astype(np.int32), target_count=len(F))
        t2, c2 = time.perf_counter(), time.process_time()
        rows.append((t1 - t0, t2 - t1, c1 - c0, c2 - c1))
        ours, ref, ours_cpu, ref_cpu = rows[-1]
        print(
            f"  {run + 1:4d} {ours:8.3f} {ref:10.3f} {ours / ref:6.2f}x {ours_cpu:9.3f} {ref_cpu:12.3f} "
            f"{ours_cpu / ref_cpu:6.2f}x {os.getloadavg()[0]:5.1f}"
        )
    ours, ref, ours_cpu, ref_cpu = np.median(rows, axis=0)
    ratios = [r[0] / r[1] for r in rows]
    print(
        f"  median: ours {ours:.3f} s, fast_simplification {ref:.3f} s (wall), {ours_cpu:.3f} s / {ref_cpu:.3f} s (CPU); "
        f"ratio within a run: median {np.median(ratios):.2f}x, range {min(ratios):.2f}-{max(ratios):.2f}x"
    )
    Vr, Fr = Vr.astype(np.float64), Fr.astype(np.int64)
    for name, vv, ff in (("ours", V, F), ("fast_simplification", Vr, Fr)):
        d = surface_distances(V0, F0, vv, ff, n_samples=20000, seed=0)
        print(
            f"  {name:20s} {len(ff):7d} faces, Hausdorff {d['hausdorff']:.6f}, mean distance {d['mean']:.7f}, "
            f"flips {face_flip_count(V0, F0, vv, ff)}, closed {is_watertight(ff)}"
        )
    # no fit (the collapses alone) and a second fit iteration (LARGE_INPUT's trade), alternating
    # with the default and fast_simplification
    cpu, results = {}, {}
    for _ in range(3):
        for refine in (None, 0, 2, "fast_simplification"):
            c0 = time.process_time()
            if refine == "fast_simplification":
                fast_simplification.simplify(V0.astype(np.float32), F0.astype(np.int32), target_count=len(F))
            else:
                results[refine] = simplify_qem(V0, F0, target_faces=target, refine=refine, progress=False)
            cpu.setdefault(refine, []).append(time.process_time() - c0)
    for refine in (0, 2):
        vv, ff = results[refine]
        d = surface_distances(V0, F0, vv, ff, n_samples=20000, seed=0)
        print(
            f"  {f'ours, refine={refine}':20s} {len(ff):7d} faces, Hausdorff {d['hausdorff']:.6f}, mean distance "
            f"{d['mean']:.7f}, CPU {np.median(cpu[refine]):.3f} s, "
            f"{np.median(cpu[refine]) / np.median(cpu['fast_simplification']):.2f}x fast_simplification's"
        )
    print(
        f"  (those two rows: medians of 3 runs each, alternating with the default, {np.median(cpu[None]):.3f} s, and "
        f"fast_simplification, {np.median(cpu['fast_simplification']):.3f} s)"
    )
    print("  (distances: two-sided, 20k area-weighted samples per side + vertices, exact point-triangle)")


def bench_marching_cubes():
    from skimage.measure import marching_cubes as sk_marching_cubes

    print("\nMarching cubes, sphere SDF r=0.8 in [-1, 1]^3, best of 3")
    print(
        f"  {'grid':>6s} {'faces':>8s} {'ours s':>8s} {'skimage s':>10s} {'ratio':>7s} "
        f"{'closed':>7s} {'euler':>6s} {'area err':>9s}"
    )
    r = 0.8
    for n in (128, 256):
        values, spacing = evaluate_on_grid(
            sdf_sphere((0, 0, 0), r), (-1, -1, -1), (1, 1, 1), (n, n, n), batch_size=1 << 20
        )
        t_ours, (V, F) = best_time(lambda: marching_cubes(values, 0.0, spacing=spacing), 3)
        t_ref, _ = best_time(lambda: sk_marching_cubes(values, 0.0, spacing=tuple(spacing)), 3)
        a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
        print(
            f"  {n:4d}^3 {len(F):8d} {t_ours:8.3f} {t_ref:10.3f} {t_ours / t_ref:6.2f}x "
            f"{str(is_watertight(F)):>7s} {euler_characteristic(V, F):6d} "
            f"{area / (4 * np.pi * r * r) - 1:+9.5f}"
        )


SECTIONS = ("loop", "qem", "qem-speed", "marching-cubes")


def main(argv):
    sections = argv or SECTIONS
    unknown = sorted(set(sections) - set(SECTIONS))
    if unknown:
        raise SystemExit(f"unknown section(s) {', '.join(unknown)}: choose from {', '.join(SECTIONS)}")
    t0 = time.perf_counter()
    print(machine_line("scipy"))
    v, f = read_bunny()
    if "loop" in sections:
        bench_loop(v, f)
    if "qem" in sections:
        bench_qem(v, f)
    if "qem-speed" in sections:
        bench_qem_speed(v, f)
    if "marching-cubes" in sections:
        bench_marching_cubes()
    print(f"\ntotal benchmark time {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])

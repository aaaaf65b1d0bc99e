import numpy as np
import pytest

from shaderlab.reference import lines


def _ends():
    rng = np.random.default_rng(5)
    cases = [(0, 0, 0, 0), (0, 0, 7, 0), (0, 0, 0, -7), (0, 0, 5, 5), (0, 0, -5, 5), (3, 2, -4, -9)]
    for dx, dy in [(8, 3), (3, 8), (-8, 3), (-3, 8), (-8, -3), (-3, -8), (8, -3), (3, -8)]:  # all octants
        cases.append((1, 1, 1 + dx, 1 + dy))
    cases += [tuple(int(v) for v in rng.integers(-40, 40, 4)) for _ in range(300)]
    return cases


@pytest.mark.parametrize("algorithm", ["dda", "midpoint", "bresenham"])
def test_lines_are_connected_and_run_from_start_to_end(algorithm):
    for x0, y0, x1, y1 in _ends():
        p = lines.ALGORITHMS[algorithm](x0, y0, x1, y1)
        assert tuple(p[0]) == (x0, y0) and tuple(p[-1]) == (x1, y1)
        assert len(p) == max(abs(x1 - x0), abs(y1 - y0)) + 1
        assert np.all(np.abs(np.diff(p, axis=0)).max(axis=1) == 1) if len(p) > 1 else True
        # every pixel is within half a pixel of the true line along the minor axis
        d = np.array([x1 - x0, y1 - y0], float)
        if d.any():
            n = np.array([-d[1], d[0]]) / np.abs(d).max()
            dist = np.abs((p - [x0, y0]) @ n)
            assert dist.max() <= 0.5 + 1e-9


def test_midpoint_and_bresenham_identical():
    for ends in _ends():
        assert np.array_equal(lines.midpoint(*ends), lines.bresenham(*ends)), ends


def test_where_dda_differs_it_is_a_tie():
    """DDA rounds ties up; midpoint/Bresenham keep the minor coordinate on a tie. Every
    difference found is a pixel where the true line passes exactly half-way."""
    differences = 0
    for x0, y0, x1, y1 in _ends():
        a, b = lines.dda(x0, y0, x1, y1), lines.bresenham(x0, y0, x1, y1)
        steep = abs(y1 - y0) > abs(x1 - x0)
        for pa, pb in zip(a, b):
            if (pa != pb).any():
                differences += 1
                major = pa[1] if steep else pa[0]
                m0, m1, n0, n1 = (y0, y1, x0, x1) if steep else (x0, x1, y0, y1)
                exact_minor = n0 + (major - m0) * (n1 - n0) / (m1 - m0)
                assert abs(exact_minor - np.floor(exact_minor) - 0.5) < 1e-9
                assert abs(pa - pb).max() == 1
    assert differences > 0  # the set contains ties, so the claim above is exercised
    # the textbook example: slope 1/2 passes half-way at x = 1
    assert lines.dda(0, 0, 4, 2)[1].tolist() == [1, 1]
    assert lines.bresenham(0, 0, 4, 2)[1].tolist() == [1, 0]


def test_draw_line_clips_to_the_image():
    img = np.zeros((10, 20), np.uint8)
    out = lines.draw_line(img, (-10, 5), (30, 5), 255)
    assert out[5].tolist() == [255] * 20 and out.sum() == 255 * 20
    assert img.sum() == 0  # the input is not modified
    assert lines.draw_line(img, (-10, -5), (-1, -1), 255).sum() == 0
    with pytest.raises(ValueError, match="algorithm"):
        lines.draw_line(img, (0, 0), (1, 1), 1, algorithm="wu")


# --- The course's algorithms beside GL's rule (reference.primitives, the diamond-exit rule) ------


def _gl(x0, y0, x1, y1, reverse=False) -> set:
    """GL's diamond-exit rule on the segment between the centres of pixels (x0, y0) and
    (x1, y1): the course's pixel (x, y) is GL's pixel centred on (x + ½, y + ½)."""
    from shaderlab.reference import primitives

    ends = np.array([[[x0 + 0.5, y0 + 0.5, 0.5], [x1 + 0.5, y1 + 0.5, 0.5]]], np.float32)
    f = primitives.rasterize_lines(ends[:, ::-1] if reverse else ends, 128, 128, "diamond_exit", band=0)
    return set(zip(f.i.tolist(), f.j.tolist()))


def _centred_ends():
    """Segments inside a 128² frame, many with ties (Δminor/Δmajor with an even Δmajor)."""
    rng = np.random.default_rng(9)
    out = [(x0 + 60, y0 + 60, x1 + 60, y1 + 60) for x0, y0, x1, y1 in _ends() if (x0, y0) != (x1, y1)]
    for _ in range(300):
        d = np.array([2 * rng.integers(1, 12), rng.integers(-11, 12)]) * rng.choice([-1, 1])
        d = d[::-1] if rng.random() < 0.5 else d
        x0, y0 = rng.integers(30, 98, 2)
        out.append((int(x0), int(y0), int(x0 + d[0]), int(y0 + d[1])))
    return out


def test_the_diamond_rule_is_bresenham_without_its_last_pixel_except_at_ties():
    """Between pixel centres GL's rule lights max(|Δx|, |Δy|) pixels, one per column (or
    row), the first and not the last (so a strip lights each shared end once); with the
    last added back it is Bresenham's set at every pixel but ties (benchmarks/lines.py, on
    2,000 segments: 1,946 pixels in 381 segments differ, all at ties)."""
    tied = 0
    for x0, y0, x1, y1 in _centred_ends():
        gl = _gl(x0, y0, x1, y1)
        assert len(gl) == max(abs(x1 - x0), abs(y1 - y0)) and (x0, y0) in gl and (x1, y1) not in gl
        bresenham = set(map(tuple, lines.bresenham(x0, y0, x1, y1).tolist()))
        differ = (gl | {(x1, y1)}) ^ bresenham
        assert differ <= lines.ties(x0, y0, x1, y1), (x0, y0, x1, y1)
        tied += bool(differ)
    assert tied > 100  # the set has ties where the rules choose differently


def test_at_a_tie_each_rule_takes_its_own_side():
    """Where the line passes half-way between two pixels: Bresenham (and the midpoint
    method) keeps the minor coordinate of the pixel before, the start's side; GL's rule
    (its end points moved by (−ε, −ε²)) takes the left pixel of a steep line and, of a
    shallow one, the upper where the slope is positive, the lower where it is negative,
    whichever way the segment runs."""
    checked = 0
    for x0, y0, x1, y1 in _centred_ends():
        steep = abs(y1 - y0) > abs(x1 - x0)
        gl = _gl(x0, y0, x1, y1) | {(x1, y1)}
        bresenham = set(map(tuple, lines.bresenham(x0, y0, x1, y1).tolist()))
        tie = lines.ties(x0, y0, x1, y1)
        for p in tie:
            q = next(q for q in tie if q != p and q[int(steep)] == p[int(steep)])
            if q < p:  # each pair once: p has the smaller minor coordinate, q the larger
                continue
            minor_step = np.sign(y1 - y0) if not steep else np.sign(x1 - x0)
            assert (p if minor_step > 0 else q) in bresenham
            slope_up = (y1 - y0) * (x1 - x0) > 0
            assert (q if not steep and slope_up else p) in gl
            checked += 1
    assert checked > 200


def test_the_diamond_rule_is_the_same_both_ways_bresenham_is_not():
    """Reversing a segment swaps which end GL's rule leaves out, nothing else; Bresenham's
    ties make it draw a reversed segment differently (benchmarks/lines.py: 752 of 2,000)."""
    asymmetric = 0
    for x0, y0, x1, y1 in _centred_ends():
        assert _gl(x0, y0, x1, y1) | {(x1, y1)} == _gl(x0, y0, x1, y1, reverse=True) | {(x0, y0)}
        forward = set(map(tuple, lines.bresenham(x0, y0, x1, y1).tolist()))
        asymmetric += forward != set(map(tuple, lines.bresenham(x1, y1, x0, y0).tolist()))
    assert asymmetric > 50


def test_ties_are_where_the_true_line_is_half_way():
    assert lines.ties(0, 0, 4, 2) == {(1, 0), (1, 1), (3, 1), (3, 2)}
    assert lines.ties(0, 0, 5, 2) == set() and lines.ties(2, 3, 2, 9) == set()
    assert lines.ties(0, 0, 2, 4) == {(0, 1), (1, 1), (1, 3), (2, 3)}

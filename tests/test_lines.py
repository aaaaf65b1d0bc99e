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

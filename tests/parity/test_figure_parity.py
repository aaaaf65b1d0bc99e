"""The curve and fractal figures through the twins (issue 16's last item): the Koch
snowflake, Lindenmayer's plant and the dragon drawn as lines, the Barnsley fern as
points, three splines as line strips, a diamond-square terrain as a Phong-shaded mesh.
On llvmpipe and softpipe, each with its profile: ids and depth equal at every pixel,
colour too but on softpipe's Phong terrain (COLOR_MEASURED)."""

from __future__ import annotations

import pytest

from shaderlab import reference
from shaderlab.comparison import color_bound

from ..conftest import assert_parity
from .figures import figure

COLOR_MEASURED = {("softpipe", "terrain"): 1}
"""The largest colour difference measured under a driver's own profile where it is not 0
(softpipe's terrain: 1 unit at 0.016% of its pixels; Phong's bound is 2)."""


@pytest.mark.parametrize("name", ["koch", "plant", "dragon", "fern", "splines", "terrain"])
def test_figure_at_parity(renderer, name):
    scene, options = figure(name, size=160, fern_points=20_000)
    options = options.with_(profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    bound = color_bound(scene, options)
    c = assert_parity(gpu, ref, f"figure_{name}", color_tolerance=bound)
    assert c.id_mismatch == c.coverage_mismatch == 0 and c.color_max_diff <= bound
    if renderer.profile.matches:  # a profile of the driver's own
        assert c.id_mismatch_ambiguous == c.coverage_mismatch_ambiguous == 0
        assert c.depth_max_diff == 0 and c.color_max_diff <= COLOR_MEASURED.get((renderer.profile.name, name), 0)
    assert c.drawn > 600  # the figure is in the frame

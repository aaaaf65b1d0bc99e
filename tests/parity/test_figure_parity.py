"""The curve and fractal figures through the twins (issue 16's last item): the Koch
snowflake, Lindenmayer's plant and the dragon drawn as lines, the Barnsley fern as
points, three splines as line strips, a diamond-square terrain as a Phong-shaded mesh.
On llvmpipe, with its profile: ids, depth and colour equal at every pixel."""

from __future__ import annotations

import pytest

from shaderlab import reference
from shaderlab.reference.compare import color_bound

from ..conftest import assert_parity
from .figures import figure


@pytest.mark.parametrize("name", ["koch", "plant", "dragon", "fern", "splines", "terrain"])
def test_figure_at_parity(renderer, name):
    scene, options = figure(name, size=160, fern_points=20_000)
    options = options.with_(profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    bound = color_bound(scene, options)
    c = assert_parity(gpu, ref, f"figure_{name}", color_tolerance=bound)
    assert c.id_mismatch == c.coverage_mismatch == 0 and c.color_max_diff <= bound
    if renderer.profile == "llvmpipe":
        assert c.id_mismatch_ambiguous == c.coverage_mismatch_ambiguous == 0
        assert c.depth_max_diff == 0 and c.color_max_diff == 0       # measured: exact, the terrain too
    assert c.drawn > 600                                             # the figure is in the frame

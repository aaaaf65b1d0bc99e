"""Texture sampling, mip chains and parameterisations, checked without a GPU."""

import numpy as np
import pytest

from shaderlab import derived
from shaderlab.reference import texture as tx
from shaderlab.scene import Material, Mesh, Texture

RNG = np.random.default_rng(8)


def _image(h, w):
    return RNG.integers(0, 256, (h, w, 4), dtype=np.uint8)


@pytest.mark.parametrize(
    "size, expected",
    [
        ((512, 512), [(512, 512), (256, 256), (128, 128)]),
        ((200, 300), [(200, 300), (100, 150), (50, 75), (25, 37), (12, 18)]),
    ],
)
def test_mip_chain_sizes_and_box_average(size, expected):
    levels = derived.mip_chain(_image(*size))
    assert [l.shape[:2] for l in levels[: len(expected)]] == expected
    assert levels[-1].shape[:2] == (1, 1)
    a = levels[0].astype(int)
    assert np.array_equal(
        levels[1].astype(int),
        (
            a[0::2, 0::2][: levels[1].shape[0], : levels[1].shape[1]]
            + a[1::2, 0::2][: levels[1].shape[0], : levels[1].shape[1]]
            + a[0::2, 1::2][: levels[1].shape[0], : levels[1].shape[1]]
            + a[1::2, 1::2][: levels[1].shape[0], : levels[1].shape[1]]
            + 2
        )
        // 4,
    )


def test_storage_overhead_approaches_one_third():
    overhead = derived.storage_overhead(derived.mip_chain(_image(512, 512)))
    print(f"mip storage overhead 512x512: {overhead:.6f} (1/3 = {1 / 3:.6f})")
    assert abs(overhead - 1 / 3) < 1e-5
    assert 0.3 < derived.storage_overhead(derived.mip_chain(_image(200, 300))) < 0.34


def test_wrap_modes():
    i = np.arange(-5, 9)
    assert tx.wrap_index(i, 4, "repeat").tolist() == [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0]
    assert tx.wrap_index(i, 4, "mirror").tolist() == [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0]
    assert tx.wrap_index(i, 4, "clamp").tolist() == [0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3]


@pytest.mark.parametrize("filter", ["nearest", "bilinear", "bicubic"])
def test_filters_reproduce_texels_at_their_centres(filter):
    image = _image(16, 8)
    t = Texture(image=image, filter=filter)
    j, i = np.mgrid[0:16, 0:8]
    u, v = (i.ravel() + 0.5) / 8, (j.ravel() + 0.5) / 16
    got = tx.sample(t, u, v)
    assert np.allclose(got * 255, t.texels[j.ravel(), i.ravel()], atol=1e-9)


def test_bilinear_is_two_lerps_along_s_then_one_along_t():
    image = np.zeros((2, 2, 4), np.uint8)
    image[1, 0], image[1, 1], image[0, 0], image[0, 1] = 0, 100, 50, 250  # row 1 is v = 0 (bottom)
    t = Texture(image=image, filter="bilinear", wrap="clamp")
    got = tx.sample(t, np.array([0.5]), np.array([0.5]))[0, 0] * 255
    assert np.isclose(got, (0 + 100 + 50 + 250) / 4)
    got = tx.sample(t, np.array([0.25 + 0.5 * 0.3]), np.array([0.25 + 0.5 * 0.6]))[0, 0] * 255
    bottom, top = 0 + 0.3 * 100, 50 + 0.3 * 200
    assert np.isclose(got, bottom + 0.6 * (top - bottom))


def test_catmull_rom_weights():
    w = tx.cubic_weights(np.array([0.0, 0.5, 0.25]))
    assert np.allclose(w.sum(axis=1), 1)
    assert np.allclose(w[0], [0, 1, 0, 0]) and np.allclose(w[1], [-0.0625, 0.5625, 0.5625, -0.0625])


def test_level_of_detail_and_fast_log2():
    t = Texture(image=_image(64, 64), filter="trilinear")
    d = np.array([0.5, 1, 2, 4, 3]) / 64
    assert np.allclose(tx.level_of_detail(t, d, 0 * d, 0 * d, d), [-1, 0, 1, 2, np.log2(3)])
    assert tx.level_of_detail(t.with_(lod_bias=1.0, max_lod=2.5), d, 0 * d, 0 * d, d).tolist() == pytest.approx(
        [0, 1, 2, 2.5, 2.5]
    )
    x = 2.0 ** np.arange(-6, 7)
    assert np.array_equal(tx.fast_log2(x), np.log2(x))  # exact at powers of two
    grid = np.linspace(1, 2, 100001)
    assert 0.085 < np.max(np.log2(grid) - tx.fast_log2(grid)) < 0.087


def test_trilinear_blends_levels_and_nearest_mipmap_picks_one():
    image = np.zeros((4, 4, 4), np.uint8)
    t = Texture(image=image, filter="trilinear")
    levels = derived.texture_levels(t)
    assert len(levels) == 3
    u = v = np.full(3, 0.5)
    assert np.allclose(tx.sample(t, u, v, np.array([-1.0, 0.5, 7.0])), 0)
    nm = Texture(image=image, filter="nearest_mipmap")
    assert tx.sample(nm, u, v, np.array([0.2, 0.6, 1.4])).shape == (3, 4)


def test_uv_parameterisations_cover_the_unit_square():
    from shaderlab import shapes

    p, _ = shapes.icosphere(3)
    for uv in (shapes.spherical_uvs(p), shapes.cylindrical_uvs(p), shapes.planar_uvs(p)):
        assert uv.min() >= 0 and uv.max() <= 1 and uv.std(axis=0).min() > 0.1


def test_tangents_are_unit_and_orthogonal_to_normals():
    from shaderlab import shapes
    from shaderlab.scene import vertex_normals

    p, f = shapes.grid(4, 4)
    uv = shapes.planar_uvs(p)
    n = vertex_normals(p.astype(np.float32), f)
    t = derived.vertex_tangents(p, n, uv, f)
    assert np.allclose(t[:, :3], [1, 0, 0]) and np.allclose(t[:, 3], 1)  # u grows along x on a z-facing grid
    flat = np.tile([0.5, 0.5, 1.0, 1.0], (len(p), 1))  # the "straight up" texel
    assert np.allclose(tx.perturbed_normal(n.astype(float), t, flat), n, atol=1e-6)


def test_texture_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.png"):
        Texture.load(tmp_path / "nope.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(ValueError, match="bad.png: cannot read this texture image"):
        Texture.load(bad)
    with pytest.raises(ValueError, match="filter must be one of"):
        Texture(image=_image(2, 2), filter="anisotropic")
    with pytest.raises(ValueError, match="image must be"):
        Texture(image=np.zeros((2, 2, 5), np.uint8))
    with pytest.raises(ValueError, match="has no uvs"):
        Mesh(positions=np.eye(3), faces=[[0, 1, 2]], material=Material(texture=Texture(image=_image(2, 2))))


def test_texture_load_and_orientation(tmp_path):
    from PIL import Image

    image = _image(4, 6)
    path = tmp_path / "t.png"
    Image.fromarray(image).save(path)
    t = Texture.load(path, filter="nearest")
    assert t.size == (6, 4) and np.array_equal(t.texels[0], image[-1])  # v = 0 is the picture's bottom row

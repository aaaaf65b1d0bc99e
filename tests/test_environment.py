"""The environment's model and reference: the specification's face table pinned at the
cube's face centres, edges and corners, the equirectangular conversion, and the global
model's formulas (reflection, Snell's law, total internal reflection, Schlick)."""

import numpy as np
import pytest

from shaderlab.environment import cube_from_equirectangular, face_direction, texel_directions
from shaderlab.reference import environment
from shaderlab.registry import CUBE_FACES
from shaderlab.scene import CubeMap, Material

# OpenGL 4.6 table 8.19, written out again here: (major axis direction, sc, tc) per face.
SPEC = {
    "+x": (lambda r: (-r[2], -r[1], r[0])),
    "-x": (lambda r: (r[2], -r[1], r[0])),
    "+y": (lambda r: (r[0], r[2], r[1])),
    "-y": (lambda r: (r[0], -r[2], r[1])),
    "+z": (lambda r: (r[0], -r[1], r[2])),
    "-z": (lambda r: (-r[0], -r[1], r[2])),
}
TARGETS = {"+x": 0x8515, "-x": 0x8516, "+y": 0x8517, "-y": 0x8518, "+z": 0x8519, "-z": 0x851A}


def spec_coordinates(r):
    a = np.abs(r)
    axis = int(np.argmax(a))  # the first of equal components, as cube_face breaks ties
    name = ("+" if r[axis] >= 0 else "-") + "xyz"[axis]
    sc, tc, ma = SPEC[name](r)
    return name, (sc / abs(ma) + 1) / 2, (tc / abs(ma) + 1) / 2


def test_the_registry_holds_the_specifications_table():
    assert list(CUBE_FACES) == list(SPEC)
    assert {f.name: f.target for f in CUBE_FACES.values()} == TARGETS
    rng = np.random.default_rng(1)
    d = rng.normal(size=(2000, 3))
    face, s, t, _ = environment.cube_coordinates(d)
    for k in range(len(d)):
        name, s0, t0 = spec_coordinates(d[k])
        assert CUBE_FACES.values()[face[k]].name == name
        assert s[k] == pytest.approx(s0, abs=1e-12) and t[k] == pytest.approx(t0, abs=1e-12)


def test_face_centres_edges_and_corners():
    """Each face's centre is (½, ½); on an edge between two faces, and at a corner of three,
    every face that ties sees it on its border (s or t at 0 or 1), and the tie goes to x,
    then y (the implementation's choice, which the parity tests excuse)."""
    for k in range(len(SPEC)):
        centre = face_direction(k, 0.5, 0.5)
        assert environment.cube_coordinates(centre[None])[0][0] == k
        for s, t in ((0, 0), (0, 1), (1, 0), (1, 1), (0, 0.5), (1, 0.5), (0.5, 0), (0.5, 1)):
            d = face_direction(k, s, t)[None]
            _, s2, t2, _ = environment.cube_coordinates(d, np.array([k]))
            assert (s2[0], t2[0]) == pytest.approx((s, t))  # the face's own coordinates, on its border
            assert environment.edge_distance(d)[0] == pytest.approx(0.0)
    corner = np.array([[1.0, 1.0, 1.0], [-1.0, 1.0, -1.0], [0.0, -1.0, -1.0]])
    assert [CUBE_FACES.values()[f].name for f in environment.cube_face(corner)] == ["+x", "-x", "-y"]
    # just off an edge the larger component wins
    assert CUBE_FACES.values()[environment.cube_face(np.array([[0.999, 1.0, 0.2]]))[0]].name == "+y"


def test_texel_directions_invert_the_face_coordinates():
    d = texel_directions(4).reshape(-1, 3)
    face, s, t, _ = environment.cube_coordinates(d)
    size = 4
    expect_face = np.repeat(np.arange(6), size * size)
    j, i = np.divmod(np.tile(np.arange(size * size), 6), size)
    assert (face == expect_face).all()
    assert np.allclose(s, (i + 0.5) / size) and np.allclose(t, (j + 0.5) / size)


def test_an_equirectangular_picture_lands_on_the_faces_it_shows():
    """A picture whose top half is white and whose bottom half is black, with a red patch
    at its centre (looking down −z, 22.5° around the horizon): +y white, −y black, −z's
    middle red, +z's not."""
    h, w = 64, 128
    image = np.zeros((h, w, 4), np.uint8)
    image[..., 3] = 255
    image[: h // 2, :, :3] = 255
    image[3 * h // 8 : 5 * h // 8, w // 2 - 4 : w // 2 + 4] = (255, 0, 0, 255)
    faces = cube_from_equirectangular(image, 16)
    assert (faces[2, ..., :3] == 255).all() and (faces[3, ..., :3] == 0).all()
    assert tuple(faces[5, 8, 8, :3]) == (255, 0, 0)  # -z, just below the horizon: the red patch
    assert tuple(faces[4, 7, 8, :3]) == (255, 255, 255)  # +z, just above the horizon, looks away from it
    cube = CubeMap.from_equirectangular(image, size=16, filter="nearest")
    assert cube.faces.shape == (6, 16, 16, 4) and np.array_equal(cube.faces, faces)


def test_cube_maps_refuse_what_they_cannot_hold():
    faces = np.zeros((6, 8, 8, 3), np.uint8)
    with pytest.raises(ValueError, match="six images"):
        CubeMap(faces=faces[:5])
    with pytest.raises(ValueError, match="square"):
        CubeMap(faces=np.zeros((6, 8, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="differ in size"):
        CubeMap(faces=[np.zeros((8, 8, 3))] * 5 + [np.zeros((4, 4, 3))])
    with pytest.raises(ValueError, match="filter must be one of"):
        CubeMap(faces=faces, filter="bicubic")
    with pytest.raises(ValueError, match="size limit"):
        CubeMap(faces=faces, max_size=4)
    given = faces.copy()
    CubeMap(faces=given)
    assert np.array_equal(given, faces)  # nothing the user passed is modified


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"reflectivity": 1.5}, "reflectivity must be a number in"),
        ({"transmission": -0.1}, "transmission must be a number in"),
        ({"ior": 0.1}, "ior must be a number in"),
        ({"ior": float("nan")}, "ior must be a number in"),
        ({"reflectivity": 0.6, "transmission": 0.6}, "at most 1"),
    ],
)
def test_material_ranges(fields, message):
    with pytest.raises(ValueError, match=message):
        Material(**fields)


def test_reflection_refraction_and_fresnel():
    n = np.array([[0.0, 1.0, 0.0]])
    theta = np.radians(40.0)
    v = np.array([[np.sin(theta), np.cos(theta), 0.0]])  # towards the eye
    r = environment.reflect(-v, n)
    assert np.allclose(r, [[-np.sin(theta), np.cos(theta), 0.0]])  # the angle of incidence, mirrored
    ior = np.array([1.5])
    facing, eta, k = environment.refraction_setup(n, v, ior)
    t = environment.refract(-v, facing, eta)
    sin_t = np.hypot(t[0, 0], t[0, 2]) / np.linalg.norm(t)
    assert sin_t == pytest.approx(np.sin(theta) / 1.5)  # Snell: n1 sin θ1 = n2 sin θ2
    # from inside (the eye behind the surface), beyond the critical angle asin(1/1.5) = 41.8°
    inside_v = -np.array([[np.sin(np.radians(45)), np.cos(np.radians(45)), 0.0]])
    facing, eta, k = environment.refraction_setup(n, inside_v, ior)
    assert eta[0] == 1.5 and k[0] < 0
    assert np.all(environment.refract(-inside_v, facing, eta) == 0)
    assert environment.fresnel_weight(np.array([0.7]), eta, k, ior)[0] == 1.0  # all of it reflected
    f0 = (0.5 / 2.5) ** 2
    assert environment.schlick_fresnel(np.array([1.0, 0.0]), np.array([1.5, 1.5])) == pytest.approx([f0, 1.0])
    w = environment.environment_weights(np.array([0.2]), np.array([0.5]), np.array([0.1]))
    assert [x[0] for x in w] == pytest.approx([0.3, 0.25, 0.45])  # sums to 1 with F anywhere

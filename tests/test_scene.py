"""Bad input gets a clear error that names the file, line or fix; input is never modified."""

import numpy as np
import pytest

from shaderlab.data import BUNNY
from shaderlab.io.meshio import MeshFileError
from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)


def test_load_bunny():
    m = Mesh.load(BUNNY)
    assert m.positions.shape == (1839, 3) and m.faces.shape == (3674, 3)
    assert m.normals.shape == (1839, 3) and np.allclose(np.linalg.norm(m.normals, axis=1), 1, atol=1e-5)
    assert m.name == "bunny.obj"


@pytest.mark.parametrize("ext", ["ply", "stl", "off", "glb"])
def test_load_other_formats_through_trimesh(tmp_path, ext):
    import trimesh

    path = tmp_path / f"box.{ext}"
    trimesh.creation.box().export(path)
    m = Mesh.load(path)
    assert len(m.faces) == 12 and np.allclose(np.abs(m.positions).max(), 0.5)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.obj"):
        Mesh.load(tmp_path / "nope.obj")


@pytest.mark.parametrize(
    "text, message",
    [
        ("v 0 0 0\nv 1 abc 0\nv 0 1 0\nf 1 2 3\n", r"bad\.obj:2: vertex is not numeric"),
        ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", r"bad\.obj:2: vertex is NaN or infinite"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n# comment\nf 1 2 7\n", r"bad\.obj:5: face index 7 is out of range"),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", r"bad\.obj:3: a face needs at least three vertices"),
        ("hello\n", r"bad\.obj: no vertices"),
    ],
)
def test_malformed_obj_names_file_and_line(tmp_path, text, message):
    path = tmp_path / "bad.obj"
    path.write_text(text)
    with pytest.raises(MeshFileError, match=message):
        Mesh.load(path)


def test_unreadable_and_unsupported_files(tmp_path):
    junk = tmp_path / "junk.ply"
    junk.write_bytes(b"\x00\x01 not a ply")
    with pytest.raises(MeshFileError, match="junk.ply"):
        Mesh.load(junk)
    with pytest.raises(MeshFileError, match="unsupported mesh format '.xyz'"):
        (tmp_path / "a.xyz").write_text("1 2 3")
        Mesh.load(tmp_path / "a.xyz")


def test_nan_and_infinite_vertices():
    p = TRI.copy()
    p[1, 1] = np.nan
    with pytest.raises(ValueError, match=r"NaN or infinite \(first: vertex 1"):
        Mesh(positions=p, faces=[[0, 1, 2]])
    p[1, 1] = np.inf
    with pytest.raises(ValueError, match="NaN or infinite"):
        Mesh(positions=p, faces=[[0, 1, 2]])


def test_out_of_range_and_negative_indices():
    with pytest.raises(ValueError, match=r"face 0 = \[0, 1, 3\] indexes a vertex out of range .*0\.\.2"):
        Mesh(positions=TRI, faces=[[0, 1, 3]])
    with pytest.raises(ValueError, match="out of range"):
        Mesh(positions=TRI, faces=[[0, -1, 2]])


def test_degenerate_faces_are_refused_with_the_fix():
    with pytest.raises(
        ValueError, match=r"degenerate faces repeat a vertex \(first: face 1 .*without_degenerate_faces"
    ):
        Mesh(positions=TRI, faces=[[0, 1, 2], [0, 0, 2]])
    faces = np.array([[0, 1, 2], [0, 0, 2]])
    assert Mesh.without_degenerate_faces(TRI, faces).tolist() == [[0, 1, 2]]


def test_shapes_and_types_are_checked():
    with pytest.raises(ValueError, match=r"positions must have shape \(N, 3\)"):
        Mesh(positions=np.zeros((3, 2)), faces=[[0, 1, 2]])
    with pytest.raises(ValueError, match=r"faces must have shape \(F, 3\)"):
        Mesh(positions=TRI, faces=[0, 1, 2])
    with pytest.raises(ValueError, match="integer vertex indices"):
        Mesh(positions=TRI, faces=[[0, 1, 1.5]])
    with pytest.raises(ValueError, match="normals must be finite"):
        Mesh(positions=TRI, faces=[[0, 1, 2]], normals=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="Material.color"):
        Material(color=(1, 0))
    with pytest.raises(ValueError, match="width"):
        RenderOptions(width=0)
    with pytest.raises(ValueError, match="traversal"):
        RenderOptions(traversal="zigzag")
    with pytest.raises(ValueError, match="profile"):
        RenderOptions(profile="nvidia")
    with pytest.raises(TypeError, match="Mesh objects"):
        Scene(meshes=(TRI,))


def test_input_arrays_are_not_modified_and_mesh_is_immutable():
    p, f = TRI.copy(), np.array([[0, 2, 1]])
    m = Mesh(positions=p, faces=f)
    p[0, 0] = 42
    assert m.positions[0, 0] == 0
    with pytest.raises(ValueError):
        m.positions[0, 0] = 1
    assert np.array_equal(f, [[0, 2, 1]])


def test_missing_normals_are_the_average_of_adjacent_face_normals():
    # two faces at a right angle sharing the edge (0, 1)
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    m = Mesh(positions=p, faces=[[0, 1, 2], [0, 3, 1]])
    assert np.allclose(m.normals[0], np.array([0, 1, 1]) / np.sqrt(2), atol=1e-6)
    assert np.allclose(m.normals[2], [0, 0, 1]) and np.allclose(m.normals[3], [0, 1, 0])


def test_camera_framing_sees_the_whole_mesh():
    from shaderlab import transforms as T

    m = Mesh.load(BUNNY)
    cam = Camera.framing(m.bounds, aspect=1.5)
    ndc = T.transform_points(cam.projection @ cam.view, m.positions)
    assert np.abs(ndc).max() <= 1

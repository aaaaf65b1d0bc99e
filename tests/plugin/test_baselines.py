"""Environment keys, file names and the baseline folders (shaderlab.testing.baselines)."""

from pathlib import Path

import pytest

from shaderlab.gl.context import ContextInfo
from shaderlab.testing.baselines import EnvironmentKey, Layout, accepted, check_key_fields, next_alternative, safe_name


def info(vendor, renderer, bits):
    return ContextInfo(
        backend="egl",
        device=None,
        vendor=vendor,
        renderer=renderer,
        version="4.5",
        subpixel_bits=bits,
        max_texture_size=16384,
        max_samples=4,
    )


@pytest.mark.parametrize(
    "vendor, renderer, bits, slug",
    [
        (
            "Mesa/X.org",
            "llvmpipe (LLVM 15.0.6, 256 bits)",
            8,
            "llvmpipe_profile-llvmpipe_sub8_llvmpipe-llvm-15.0.6-256-bits",
        ),
        ("Mesa/X.org", "softpipe", 4, "softpipe_profile-softpipe_sub4_softpipe"),
        (
            "NVIDIA Corporation",
            "NVIDIA GeForce RTX 3080/PCIe/SSE2",
            8,
            "nvidia_profile-exact_sub8_nvidia-geforce-rtx-3080-pcie-sse2",
        ),
        (
            "AMD",
            "AMD Radeon RX 6800 (navi21, LLVM 15.0.7, DRM 3.49, 6.1.0)",
            8,
            "amd_profile-exact_sub8_amd-radeon-rx-6800-navi21-llvm-15.0.7-drm-3.49-6.1.0",
        ),
    ],
)
def test_the_key_names_family_profile_subpixel_bits_and_renderer(vendor, renderer, bits, slug):
    key = EnvironmentKey.of(info(vendor, renderer, bits))
    assert key.slug == slug
    assert key.describe().startswith(f"driver {slug.split('_')[0]}, profile ")


def test_the_key_can_leave_the_renderer_string_out():
    key = EnvironmentKey.of(
        info("Mesa/X.org", "llvmpipe (LLVM 16.0.1, 256 bits)", 8),
        check_key_fields(["family", "subpixel_bits", "profile"], "pyproject.toml"),
    )
    assert key.slug == "llvmpipe_profile-llvmpipe_sub8"
    with pytest.raises(ValueError, match=r"pyproject.toml: key must be a non-empty list of family, profile"):
        check_key_fields(["family", "gpu"], "pyproject.toml")


@pytest.mark.parametrize(
    "text, expected",
    [
        ("test_plain", "test_plain"),
        ("test_x[phong-2]", "test_x[phong-2]"),
        ("class.test_y[a=1,b=+2.5]", "class.test_y[a=1,b=+2.5]"),
    ],
)
def test_names_that_are_already_safe_are_kept(text, expected):
    assert safe_name(text) == expected


def test_unsafe_names_are_replaced_and_kept_apart_by_a_hash():
    a, b = safe_name("test_x[a/b]"), safe_name("test_x[a b]")
    assert a.startswith("test_x[a_b]~") and b.startswith("test_x[a_b]~") and a != b
    assert "@" not in safe_name("name@2") and len(safe_name("x" * 500)) < 120


IDS = [
    "test_x",
    "test_X",
    "TEST_x",
    "A::test_y",
    "A.test_y",
    "a.test_y",
    "A::B::test_y",
    "A.B::test_y",
    "test_z[a/b]",
    "test_z[a b]",
    "test_z[a_b]",
    "test_z[a:b]",
    "test_z[.5]",
    "test_z[5]",
    ".test_z",
    "test_z.",
    "x" * 150,
    "x" * 151,
]


def test_folder_names_are_injective_even_ignoring_case(tmp_path):
    """Ids that differ only by punctuation or case never share a baseline folder, on a
    case-sensitive file system or not."""
    layout = Layout(rootdir=tmp_path)
    module = tmp_path / "test_m.py"
    folders = [layout.test_dir(module, test, "k").name for test in IDS]
    assert len({f.lower() for f in folders}) == len(IDS), sorted(folders)
    assert layout.test_dir(module, "test_x", "k").name == "test_x"  # a plain lowercase id is its own name
    assert layout.test_dir(module, "A::test_y", "k").name.startswith("A.test_y~")  # readable, kept apart


def test_accepted_baselines_in_numeric_order(tmp_path):
    for name in ("v.png", "v@10.png", "v@2.png", "w.png", "v@x.png", "vv@3.png"):
        (tmp_path / name).write_bytes(b"")
    assert [p.name for p in accepted(tmp_path, "v")] == ["v.png", "v@2.png", "v@10.png"]
    assert next_alternative(tmp_path, "v").name == "v@11.png"
    assert next_alternative(tmp_path, "w").name == "w@2.png"
    assert accepted(tmp_path / "missing", "v") == []


def test_layout_beside_the_module_or_under_one_root(tmp_path):
    module = tmp_path / "tests" / "render" / "test_scene.py"
    beside = Layout(rootdir=tmp_path)
    assert beside.test_dir(
        module, "TestA::test_b[1]", "k"
    ) == tmp_path / "tests" / "render" / "baselines" / "k" / "test_scene" / safe_name(
        "TestA::test_b[1]", readable="TestA.test_b[1]"
    )
    assert beside.test_dir(module, "TestA::test_b[1]", "k").name.startswith("TestA.test_b[1]~")
    one = Layout(rootdir=tmp_path, root=tmp_path / "golden")
    folder = one.test_dir(module, "test_b", "k")
    assert folder == tmp_path / "golden" / "k" / "tests" / "render" / "test_scene" / "test_b"
    assert one.module_of(folder.parent, tmp_path / "golden" / "k", module) == module
    assert Path(beside.module_of(beside.module_dir(module, "k"), beside.key_dir(module, "k"), module)) == module


def test_installing_shaderlab_registers_the_plugin():
    from importlib import metadata

    plugins = {e.name: e.value for e in metadata.entry_points(group="pytest11")}
    assert plugins.get("shaderlab") == "shaderlab.testing.plugin"

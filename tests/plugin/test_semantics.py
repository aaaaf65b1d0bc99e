"""Plugin semantics a reviewer can predict (issue 22), each on a downstream project run by
pytest in a subprocess: alpha in every tier, replacement programs the scene does not use,
relative program paths, baseline folders that no two ids share, 16-bit baselines, a
report that counts every failure, and I/O errors in one line that fail the run. (The
tolerance that replaces the others whole: test_baseline_flow.py.)"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from shaderlab.testing.baselines import Layout

from .conftest import gradient, needs_a_drawing_gpu, output, read_png
from .test_gpu_flow import SPHERE


def _outcomes(result) -> dict:
    """{test name: PASSED | FAILED | ERROR} from the -rA summary."""
    found = {}
    for line in result.outlines:
        word, _, rest = line.partition(" ")
        if word in ("PASSED", "FAILED", "ERROR") and "::" in rest:
            found[rest.split(" ")[0].split("::", 1)[1]] = word
    return found


def _folder(downstream, module: str, test: str, key: str):
    return Layout(rootdir=downstream.path).test_dir(downstream.path / f"{module}.py", test, key)


def test_ssim_and_flip_refuse_a_transparent_image_with_the_right_colours(downstream, key):
    downstream.write(
        test_alpha="""
        import numpy as np
        from images import gradient

        def rgba(alpha):
            return np.concatenate([gradient(64, 64), np.full((64, 64, 1), alpha, np.uint8)], axis=2)

        def test_ssim_opaque(image_baseline):
            image_baseline(rgba(255), max_diff=255, ssim=0.98)

        def test_ssim_transparent(image_baseline):
            image_baseline(rgba(0), max_diff=255, ssim=0.98)

        def test_flip_transparent(image_baseline):
            image_baseline(rgba(0), max_diff=255, flip=0.05)
    """
    )
    for test in ("test_ssim_opaque", "test_ssim_transparent", "test_flip_transparent"):
        downstream.baseline(key, "test_alpha", test, gradient(64, 64))  # an opaque RGB baseline
    result = downstream.run("-rA")
    assert _outcomes(result) == {
        "test_ssim_opaque": "PASSED",
        "test_ssim_transparent": "FAILED",
        "test_flip_transparent": "FAILED",
    }, output(result)
    result.stdout.fnmatch_lines(["*FAILED: SSIM 0.* is below 0.98"])
    result.stdout.fnmatch_lines(["*FAILED: FLIP mean error 0.* is above 0.05"])


def test_a_replacement_program_the_scene_does_not_use_is_an_error_naming_it(downstream, gpu_draws):
    needs_a_drawing_gpu(gpu_draws)
    (downstream.path / "not-glsl-at-all.glsl").write_text("this is not GLSL at all\n")
    downstream.write(
        scenes=SPHERE,
        test_unused="""
        from scenes import sphere, RenderOptions

        def test_phong_with_an_unlit_replacement(assert_matches_reference):
            assert_matches_reference(
                sphere(), RenderOptions(width=32, height=32, shading="phong"), programs={"unlit": "not-glsl-at-all.glsl"}
            )
    """,
    )
    result = downstream.run()
    result.assert_outcomes(failed=1)
    text = output(result)
    assert "programs={...} replaces 'unlit', which this scene and these options do not draw with" in text, text
    assert "(they use: phong)" in text and "the file was never compiled" in text


def test_relative_program_paths_are_taken_from_the_tests_file(downstream, gpu_draws):
    needs_a_drawing_gpu(gpu_draws)
    from shaderlab.gl.programs import SHADER_DIR

    sub = downstream.path / "sub"
    sub.mkdir()
    (sub / "__init__.py").write_text("")
    (sub / "my_unlit.glsl").write_text((SHADER_DIR / "unlit.glsl").read_text())
    downstream.write(scenes=SPHERE)
    (sub / "test_programs.py").write_text(
        "from scenes import sphere, RenderOptions\n\n"
        "def test_beside_me(assert_matches_reference):\n"
        "    assert_matches_reference(sphere(), RenderOptions(width=32, height=32), programs={'unlit': 'my_unlit.glsl'})\n\n"
        "def test_missing(assert_matches_reference):\n"
        "    assert_matches_reference(sphere(), RenderOptions(width=32, height=32), programs={'unlit': 'gone.glsl'})\n"
    )
    result = downstream.run("-rA", "sub/test_programs.py")  # from the project's root, not sub/
    assert _outcomes(result) == {"test_beside_me": "PASSED", "test_missing": "FAILED"}, output(result)
    text = output(result)
    assert f"programs={{'unlit': 'gone.glsl'}}: no file {sub / 'gone.glsl'}" in text
    assert "a relative path is taken from the test's folder" in text


def test_ids_that_differ_only_by_punctuation_or_case_never_share_a_folder(downstream, key):
    downstream.write(
        test_ids="""
        import pytest
        from images import variant

        @pytest.mark.parametrize("k", [1, 2], ids=["x::y", "x.y"])
        def test_p(image_baseline, k):
            image_baseline(variant(k))

        def test_Case(image_baseline):
            image_baseline(variant(3))

        def test_case(image_baseline):
            image_baseline(variant(4))
    """
    )
    downstream.run("--shaderlab-update").assert_outcomes(passed=4)
    again = downstream.run()
    again.assert_outcomes(passed=4)  # each found its own baseline, none the other's
    tests = ("test_p[x::y]", "test_p[x.y]", "test_Case", "test_case")
    folders = [_folder(downstream, "test_ids", t, key) for t in tests]
    assert len({f.name.lower() for f in folders}) == 4  # apart on a case-insensitive file system too
    for k, folder in zip((1, 2, 3, 4), folders, strict=True):
        assert [p.name for p in folder.iterdir()] == ["image.png"]
        assert (read_png(folder / "image.png")[4, 4] == (40 * k, 0, 255 - 40 * k)).all()


def _png16(path, rgb16: np.ndarray):
    h, w, _ = rgb16.shape
    rows = b"".join(b"\x00" + row.astype(">u2").tobytes() for row in rgb16)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", w, h, 16, 2, 0, 0, 0)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")
    )


def test_a_16_bit_baseline_is_refused_with_the_fix(downstream, key):
    downstream.write(
        test_deep="""
        from images import gradient

        def test_deep(image_baseline):
            image_baseline(gradient())
    """
    )
    # its high bytes are the image: read as 8-bit without a word, it would pass
    _png16(_folder(downstream, "test_deep", "test_deep", key) / "image.png", gradient().astype(np.uint16) * 257)
    result = downstream.run()
    result.assert_outcomes(failed=1)
    text = output(result)
    assert "image.png: is a 16-bit PNG; baselines are compared as 8-bit RGB or RGBA" in text, text
    assert "8 bits per channel" in text and "--shaderlab-update" in text


CONFTEST_READ_ONLY = """
import tempfile

import pytest


@pytest.fixture(autouse=True)
def read_only_baselines(monkeypatch):
    # as a read-only folder does, for a user whom chmod stops (root is not stopped)
    real = tempfile.mkstemp

    def mkstemp(*args, dir=None, **kwargs):
        if dir and "baselines" in str(dir):
            raise PermissionError(13, "Permission denied", dir)
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
"""


def test_a_baseline_that_cannot_be_written_fails_in_one_line_and_the_run_fails(downstream, key):
    downstream.write(
        conftest=CONFTEST_READ_ONLY,
        test_write="""
        from images import gradient

        def test_new(image_baseline):
            image_baseline(gradient())
    """,
    )
    result = downstream.run("--shaderlab-update")
    assert result.ret != 0
    result.assert_outcomes(failed=1)
    target = f"baselines/{key}/test_write/test_new/image.png"
    lines = [line for line in result.outlines if "cannot write the baseline" in line]
    assert lines and lines[0].endswith(
        f"test_write.py::test_new · image: cannot write the baseline {target}: Permission denied"
    )
    text = output(result)
    assert "Traceback" not in text and "PermissionError" not in text.replace("short test summary", "")
    assert "1 image comparisons: 1 error" in text


def test_the_report_counts_every_failure_pytest_counts(downstream, key):
    downstream.write(
        scenes=SPHERE,
        test_failures="""
        import numpy as np
        from images import gradient
        from shaderlab.scene import Frame
        from shaderlab.testing.plugin import assert_frames_match

        def test_differs(image_baseline):
            image_baseline(gradient()[::-1].copy())

        def test_missing(image_baseline):
            image_baseline(gradient(), name="nowhere")

        def test_float_image(image_baseline):
            image_baseline(np.zeros((4, 4, 3)))

        def test_frames_of_two_sizes():
            a = Frame(color=np.zeros((4, 4, 4), np.uint8))
            assert_frames_match(a, Frame(color=np.zeros((5, 4, 4), np.uint8)))

        def test_fails_after_a_passing_comparison(image_baseline):
            image_baseline(gradient())
            assert False, "the test's own check"

        def test_passes(image_baseline):
            image_baseline(gradient(), name="again")
    """,
    )
    for test, name in (
        ("test_differs", "image.png"),
        ("test_fails_after_a_passing_comparison", "image.png"),
        ("test_passes", "again.png"),
    ):
        downstream.baseline(key, "test_failures", test, gradient(), name=name)
    result = downstream.run("--shaderlab-report", "report")
    result.assert_outcomes(passed=1, failed=5)
    summary = downstream.summary()
    totals = summary["totals"]
    assert totals["tests_failed"] == 5
    assert (totals["failed"], totals["missing"], totals["error"], totals["passed"]) == (1, 1, 2, 2)
    assert summary["failed_elsewhere"] == ["test_failures.py::test_fails_after_a_passing_comparison"]
    errors = {r["nodeid"].split("::")[1]: r["summary"] for r in summary["comparisons"] if r["status"] == "error"}
    assert "expected an (H, W, 3|4) uint8 array" in errors["test_float_image"]
    assert "frames differ in size" in errors["test_frames_of_two_sizes"]
    page = (downstream.path / "report" / "index.html").read_text()
    assert "tests failed: <b>5</b>" in page and "1 tests failed outside an image comparison" in page
    assert "6 image comparisons: 2 passed, 1 failed, 2 error, 1 missing" in output(result)


def test_assert_matches_reference_uses_the_policy_and_catches_a_darker_half(downstream, gpu_draws):
    """The fixture's bounds are policy_bounds' (as `shaderlab compare`'s): the derived depth
    bound under exact, and the bias stage, which a replacement 1.5% darker on half the
    image fails although every pixel is within the colour bound (issue 22)."""
    needs_a_drawing_gpu(gpu_draws)
    from shaderlab.gl.programs import SHADER_DIR

    source = (SHADER_DIR / "phong.glsl").read_text()
    lit = "phong_lighting(v_world, n, material_color.rgb * texel.rgb)"  # before output_color encodes it
    assert source.count(lit) == 1
    (downstream.path / "darker.glsl").write_text(
        source.replace(lit, f"({lit} * (gl_FragCoord.x < 24.0 ? 1.0 : 0.985))")
    )
    downstream.write(
        scenes=SPHERE.replace("color=(0.9, 0.5, 0.2)", "color=(0.5, 0.4, 0.3), ks=0.1"),
        test_policy="""
        from shaderlab import reference
        from shaderlab.comparison import policy_bounds
        from scenes import sphere, RenderOptions

        OPTIONS = RenderOptions(width=48, height=48, shading="phong")

        def test_policy(assert_matches_reference, shaderlab_renderer):
            report = assert_matches_reference(sphere(), OPTIONS, profile=shaderlab_renderer.profile_named("exact"))
            ref = reference.render(sphere(), OPTIONS.with_(profile=shaderlab_renderer.profile_named("exact")))
            bounds = policy_bounds(sphere(), OPTIONS, ref)
            assert report.depth_tolerance_derived and report.color_tolerance == bounds.color
            assert report.bias_tolerance == tuple(bounds.bias)

        def test_darker_half(assert_matches_reference):
            assert_matches_reference(sphere(), OPTIONS, programs={"phong": "darker.glsl"})
    """,
    )
    result = downstream.run("-rA")
    assert _outcomes(result) == {"test_policy": "PASSED", "test_darker_half": "FAILED"}, output(result)
    result.stdout.fnmatch_lines(
        ["*color (unorm8): max |diff| *, 0 pixels over bound 2*", "*over in R, G*", "*first differing stage is bias"],
        consecutive=False,
    )

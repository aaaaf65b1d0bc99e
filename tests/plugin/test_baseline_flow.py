"""The plugin on a small downstream project, run by pytest in a subprocess: missing
baselines, the update flow, failures and their report, several accepted baselines,
tolerances from pyproject.toml, markers and arguments, perceptual metrics, unused
baselines and misuse."""

from __future__ import annotations

import numpy as np

from shaderlab.testing.imagediff import Tolerance, compare_images

from .conftest import command_prefix, gradient, key_of, needs_a_drawing_gpu, output, printed_command, read_png, variant


def test_missing_baseline_gives_the_command_and_update_writes_only_what_is_missing_or_changed(downstream, key):
    downstream.write(
        test_render="""
        from images import gradient, shift

        def test_a(image_baseline):
            image = gradient()
            image[0, 0, 0] += shift()
            image_baseline(image)

        def test_b(image_baseline):
            image_baseline(gradient()[::-1].copy(), name="flipped")
    """
    )
    a_png = downstream.baseline_dir(key, "test_render", "test_a") / "image.png"
    b_png = downstream.baseline_dir(key, "test_render", "test_b") / "flipped.png"

    first = downstream.run()
    first.assert_outcomes(failed=2)
    assert key_of(first) == key
    first.stdout.fnmatch_lines(
        [
            "*no baseline for test_render.py::test_a · image",
            f"  environment key: {key} (driver *",
            "  expected at: baselines/*/test_render/test_a/image.png",
            f"  create it with: {command_prefix()}python -m pytest --shaderlab-update test_render.py::test_a",
        ]
    )
    assert not a_png.exists() and not b_png.exists()

    # the printed command, as printed, writes test_a's baseline only
    created = downstream.run_command(printed_command(first, "create it with:"))
    created.assert_outcomes(passed=1)
    assert (read_png(a_png) == gradient()).all() and not b_png.exists()
    a_bytes, a_time = a_png.read_bytes(), a_png.stat().st_mtime_ns

    downstream.run().assert_outcomes(passed=1, failed=1)
    update = downstream.run("--shaderlab-update")
    update.assert_outcomes(passed=2)
    assert (read_png(b_png) == gradient()[::-1]).all()
    assert a_png.read_bytes() == a_bytes and a_png.stat().st_mtime_ns == a_time  # matched: left alone
    assert "wrote baselines/" in output(update) and "test_a/image.png" not in output(update)

    # a changed image fails, and the update rewrites that one only
    b_time = b_png.stat().st_mtime_ns
    changed = downstream.run(env={"DOWNSTREAM_SHIFT": 3})
    changed.assert_outcomes(passed=1, failed=1)
    changed.stdout.fnmatch_lines(
        [
            "*image differs from its baseline: test_render.py::test_a · image",
            "  max channel difference 3; 1 of 1536 pixels differ (0.07%)",
            "  FAILED: 1 pixels differ by more than 0 (up to 3)",
        ]
    )
    downstream.run("--shaderlab-update", env={"DOWNSTREAM_SHIFT": 3}).assert_outcomes(passed=2)
    assert read_png(a_png)[0, 0, 0] == 3 and b_png.stat().st_mtime_ns == b_time
    downstream.run(env={"DOWNSTREAM_SHIFT": 3}).assert_outcomes(passed=2)


def test_a_failure_reports_the_right_images_and_sizes_that_differ(downstream, key):
    downstream.write(
        test_report="""
        from images import gradient

        def test_changed(image_baseline):
            image = gradient()
            image[4:12, 4:12] = (0, 0, 255)
            image_baseline(image)

        def test_resized(image_baseline):
            image_baseline(gradient(30, 40))

        def test_same(image_baseline):
            image_baseline(gradient())
    """
    )
    for test in ("test_changed", "test_same"):
        downstream.baseline(key, "test_report", test, gradient())
    downstream.baseline(key, "test_report", "test_resized", gradient(32, 48))

    result = downstream.run("--shaderlab-report", "report")
    result.assert_outcomes(passed=1, failed=2)
    assert output(result).count(f"environment key: {key} (") == 2  # in every failure
    result.stdout.fnmatch_lines(
        ["*size differs: obtained 40×30, baseline 48×32 (width×height); the diff is padded to 48×32"]
    )

    summary = downstream.summary()
    records = {r["nodeid"].split("::")[1]: r for r in summary["comparisons"]}
    assert summary["totals"] == {
        "comparisons": 3,
        "failed": 2,
        "error": 0,
        "missing": 0,
        "written": 0,
        "passed": 1,
        "tests_failed": 2,
    }
    assert summary["failed_elsewhere"] == []
    assert summary["environment"]["slug"] == key
    changed = records["test_changed"]
    command = f"{command_prefix()}python -m pytest --shaderlab-update test_report.py::test_changed"
    assert changed["status"] == "failed" and changed["update_command"] == command
    images = {role: read_png(path) for role, path in changed["images"].items()}
    assert sorted(images) == ["diff", "expected", "obtained"]
    obtained = gradient()
    obtained[4:12, 4:12] = (0, 0, 255)
    assert (images["expected"] == gradient()).all() and (images["obtained"] == obtained).all()
    red = (images["diff"] == (255, 0, 0)).all(axis=2)
    assert red[4:12, 4:12].all() and red.sum() == 64 and (images["diff"][~red] == 0).all()

    resized = {role: read_png(path) for role, path in records["test_resized"]["images"].items()}
    assert resized["obtained"].shape == (30, 40, 3) and resized["expected"].shape == (32, 48, 3)
    magenta = (resized["diff"] == (255, 0, 255)).all(axis=2)
    assert resized["diff"].shape == (32, 48, 3) and magenta.sum() == 32 * 48 - 30 * 40
    assert records["test_same"]["images"] == {} and records["test_same"]["metrics"]["max_diff"] == 0

    listed = (downstream.path / "report" / "failed-images.txt").read_text().splitlines()
    assert len(listed) == 6 and all((downstream.path / p).is_file() for p in listed)
    page = (downstream.path / "report" / "index.html").read_text()
    assert page.count("data:image/png;base64,") == 6 and "<img" in page and "src='images/" not in page
    assert command in page


def test_several_accepted_baselines_for_one_key(downstream, key):
    downstream.write(
        test_alternatives="""
        from images import variant

        def test_first(image_baseline):
            image_baseline(variant(1), name="v")

        def test_second(image_baseline):
            image_baseline(variant(2), name="v")

        def test_third(image_baseline):
            image_baseline(variant(3), name="v")

        def test_fourth(image_baseline):
            image_baseline(variant(4), name="v")
    """
    )
    for test in ("test_first", "test_second", "test_third"):
        downstream.baseline(key, "test_alternatives", test, variant(1), "v.png")
        downstream.baseline(key, "test_alternatives", test, variant(2), "v@2.png")
    fourth = downstream.baseline_dir(key, "test_alternatives", "test_fourth")
    for name, k in (("v.png", 1), ("v@2.png", 2), ("v@5.png", 5)):
        downstream.baseline(key, "test_alternatives", "test_fourth", variant(k), name)

    result = downstream.run()
    result.assert_outcomes(passed=2, failed=2)
    result.stdout.fnmatch_lines(
        [
            "*image differs from its baseline: test_alternatives.py::test_third · v",
            "  baseline:    baselines/*/test_third/v@2.png (the closest)",
            "               baselines/*/test_third/v.png",
            "  max channel difference 40; 64 of 1536 pixels differ (4.17%)",
        ]
    )

    added = downstream.run("--shaderlab-add-baseline", "-k", "third")
    added.assert_outcomes(passed=1)
    third = downstream.baseline_dir(key, "test_alternatives", "test_third")
    assert sorted(p.name for p in third.iterdir()) == ["v.png", "v@2.png", "v@3.png"]
    assert (read_png(third / "v@3.png") == variant(3)).all()

    replaced = downstream.run("--shaderlab-update")
    replaced.assert_outcomes(passed=4)
    assert sorted(p.name for p in fourth.iterdir()) == ["v.png"] and (read_png(fourth / "v.png") == variant(4)).all()
    replaced.stdout.fnmatch_lines(
        [
            "*removed baselines/*/test_fourth/v@2.png (replaced by the one written)",
            "*removed baselines/*/test_fourth/v@5.png (replaced by the one written)",
        ]
    )
    assert len(list(third.iterdir())) == 3  # matched: left alone
    downstream.run().assert_outcomes(passed=4)


def test_the_nearest_tolerance_replaces_the_others_whole(downstream, key):
    """A call's tolerance, else the nearest marker's, else the project's: taken whole, never
    merged field by field, so a strict call cannot be loosened by the project (issue 22:
    max_diff=0 under a project fuzzy = [[8, 50]] passed 10 pixels off by 5)."""
    downstream.pyproject("[tool.shaderlab.tolerance]\nmax_diff = 1\nfuzzy = [[8, 50]]\n")
    downstream.write(
        test_tolerance="""
        import pytest
        from images import bumped

        def test_project_allows_it(image_baseline):
            image_baseline(bumped(5, pixels=10))

        def test_strict_call_is_not_loosened(image_baseline):
            image_baseline(bumped(5, pixels=10), max_diff=0)

        def test_call_fields_left_out_are_the_defaults(image_baseline):
            image_baseline(bumped(1), fuzzy=[(8, 50)])

        def test_perceptual_call_under_a_fuzzy_project(image_baseline):
            image_baseline(bumped(5, pixels=10), max_diff=255, ssim=0.98)

        @pytest.mark.shaderlab_tolerance(max_diff=0)
        def test_marker_replaces_the_project(image_baseline):
            image_baseline(bumped(5, pixels=10))

        @pytest.mark.shaderlab_tolerance(max_diff=0)
        def test_call_replaces_the_marker(image_baseline):
            image_baseline(bumped(5, pixels=10), max_diff=5)

        class TestNearest:
            pytestmark = pytest.mark.shaderlab_tolerance(max_diff=5)

            @pytest.mark.shaderlab_tolerance(fuzzy=[(5, 9)])
            def test_nearest_marker_wins(self, image_baseline):
                image_baseline(bumped(5, pixels=10))
    """
    )
    tests = (
        "test_project_allows_it",
        "test_strict_call_is_not_loosened",
        "test_call_fields_left_out_are_the_defaults",
        "test_perceptual_call_under_a_fuzzy_project",
        "test_marker_replaces_the_project",
        "test_call_replaces_the_marker",
    )
    from shaderlab.testing.baselines import Layout

    layout = Layout(rootdir=downstream.path)
    for test in tests + ("TestNearest::test_nearest_marker_wins",):
        folder = layout.test_dir(downstream.path / "test_tolerance.py", test, key)
        downstream.baseline(key, "test_tolerance", folder.name, gradient())
    result = downstream.run("-rA")
    outcomes = {
        line.split("::")[-1].split(" ")[0]: line.split(" ")[0]
        for line in result.outlines
        if line.startswith(("PASSED ", "FAILED "))
    }
    assert outcomes == {
        "test_project_allows_it": "PASSED",
        "test_strict_call_is_not_loosened": "FAILED",
        "test_call_fields_left_out_are_the_defaults": "FAILED",  # max_diff 0, not the project's 1
        "test_perceptual_call_under_a_fuzzy_project": "PASSED",  # no merge, so no conflict with fuzzy
        "test_marker_replaces_the_project": "FAILED",
        "test_call_replaces_the_marker": "PASSED",
        "test_nearest_marker_wins": "FAILED",  # the test's budget of 9, not the class's max_diff 5
    }, output(result)
    result.stdout.fnmatch_lines(
        [
            "*test_strict_call_is_not_loosened · image",
            "*  tolerance: exact",
            "*  FAILED: 10 pixels differ by more than 0 (up to 5)",
        ],
        consecutive=False,
    )
    result.stdout.fnmatch_lines(
        [
            "*test_nearest_marker_wins · image",
            "*  tolerance: exact, at most 9 pixels by 1..5",
            "*  FAILED: 10 pixels differ by 1..5, at most 9 allowed",
        ],
        consecutive=False,
    )
    text = output(result)
    assert "settings: " in text and "[tool.shaderlab]" in text
    assert "  tolerance from: image_baseline(...) in test_tolerance.py::test_strict_call_is_not_loosened" in text
    assert "  tolerance from: @pytest.mark.shaderlab_tolerance on test_tolerance.py::test_marker_replaces" in text

    downstream.pyproject("[tool.shaderlab.tolerance]\nmax_diff = 300\n")
    bad = downstream.run()
    assert bad.ret != 0
    assert "pyproject.toml [tool.shaderlab.tolerance]: max_diff must be an integer in 0..255" in output(bad)
    downstream.pyproject("[tool.shaderlab.tolerance]\nmax_diff = 8\nfuzzy = [[8, 50]]\n")
    conflict = downstream.run()
    assert conflict.ret != 0
    assert "pyproject.toml [tool.shaderlab.tolerance]: fuzzy: each bound must be an integer above" in output(conflict)
    downstream.pyproject("[tool.shaderlab]\nbaseline = 'x'\n")
    typo = downstream.run()
    assert typo.ret != 0
    assert "pyproject.toml [tool.shaderlab]: unknown key 'baseline'; the keys are baselines, key," in output(typo)


def test_ssim_and_flip_thresholds(downstream, key):
    downstream.write(
        test_perceptual="""
        import numpy as np
        from images import gradient

        def noisy():
            rng = np.random.default_rng(3)
            return np.clip(gradient(64, 64).astype(int) + rng.integers(-2, 3, (64, 64, 3)), 0, 255).astype(np.uint8)

        def square():
            image = gradient(64, 64)
            image[16:48, 16:48] = 255
            return image

        def test_ssim_accepts_noise(image_baseline):
            image_baseline(noisy(), max_diff=255, ssim=0.98)

        def test_ssim_refuses_a_square(image_baseline):
            image_baseline(square(), max_diff=255, ssim=0.98)

        def test_flip_accepts_noise(image_baseline):
            image_baseline(noisy(), max_diff=255, flip=0.03)

        def test_flip_refuses_a_square(image_baseline):
            image_baseline(square(), max_diff=255, flip=0.03)
    """
    )
    for test in (
        "test_ssim_accepts_noise",
        "test_ssim_refuses_a_square",
        "test_flip_accepts_noise",
        "test_flip_refuses_a_square",
    ):
        downstream.baseline(key, "test_perceptual", test, gradient(64, 64))
    result = downstream.run("--shaderlab-report", "report")
    result.assert_outcomes(passed=2, failed=2)
    result.stdout.fnmatch_lines(["*FAILED: SSIM 0.66* is below 0.98"])
    result.stdout.fnmatch_lines(["*FAILED: FLIP mean error 0.31* is above 0.03"])

    rng = np.random.default_rng(3)
    noisy = np.clip(gradient(64, 64).astype(int) + rng.integers(-2, 3, (64, 64, 3)), 0, 255).astype(np.uint8)
    here = compare_images(noisy, gradient(64, 64), Tolerance(max_diff=255, ssim=0.98, flip=0.03))
    records = {r["nodeid"].split("::")[1]: r for r in downstream.summary()["comparisons"]}
    assert abs(records["test_ssim_accepts_noise"]["metrics"]["ssim"] - here.ssim) < 1e-9
    assert abs(records["test_flip_accepts_noise"]["metrics"]["flip"] - here.flip) < 1e-6
    flip_map = read_png(records["test_flip_refuses_a_square"]["images"]["flip"])
    assert flip_map.shape == (64, 64, 3) and flip_map[16:48, 16:48].mean() > flip_map[:8].mean() + 50


def test_unused_baselines_are_listed_but_never_those_a_run_cannot_judge(downstream, key):
    downstream.write(
        test_unused="""
        import pytest
        from images import gradient

        def test_used(image_baseline):
            image_baseline(gradient())

        @pytest.mark.skip(reason="not here")
        def test_skipped(image_baseline):
            image_baseline(gradient())

        def test_failing(image_baseline):
            assert False, "before its comparisons"
    """
    )
    for test, name in (
        ("test_used", "image.png"),
        ("test_used", "old.png"),
        ("test_renamed", "image.png"),
        ("test_skipped", "image.png"),
        ("test_failing", "extra.png"),
    ):
        downstream.baseline(key, "test_unused", test, gradient(), name)
    downstream.baseline("some-other-driver", "test_unused", "test_renamed", gradient())
    downstream.baseline(key, "test_deleted_module", "test_x", gradient())

    result = downstream.run("--shaderlab-warn-unused")
    result.assert_outcomes(passed=1, failed=1, skipped=1)
    lines = [line.strip() for line in output(result).splitlines()]
    start = next(k for k, line in enumerate(lines) if "unused baselines" in line)
    assert lines[start].startswith("3 unused baselines")
    assert lines[start + 1 : start + 4] == [
        f"baselines/{key}/test_deleted_module/test_x/image.png",
        f"baselines/{key}/test_unused/test_renamed/image.png",
        f"baselines/{key}/test_unused/test_used/old.png",
    ]

    # one test selected: test_renamed's module was not collected in full, so it is not judged
    partial = downstream.run("--shaderlab-warn-unused", "test_unused.py::test_used")
    assert "test_renamed" not in output(partial) and "test_used/old.png" in output(partial)


def test_misuse_is_refused_clearly_and_a_disabled_plugin_fails_loudly(downstream):
    downstream.write(
        test_misuse="""
        import numpy as np
        import pytest
        from images import gradient

        def test_float_image(image_baseline):
            image_baseline(np.zeros((4, 4, 3), np.float32))

        def test_same_name_twice(image_baseline):
            image_baseline(gradient(), key="reference")
            image_baseline(gradient(), key="reference")

        @pytest.mark.shaderlab_tolerance(max_diff=1)
        def test_marker_without_comparison():
            pass
    """
    )
    result = downstream.run("--shaderlab-update")
    result.assert_outcomes(passed=1, failed=2, warnings=1)
    text = output(result)
    assert (
        "ValueError: image_baseline: expected an (H, W, 3|4) uint8 array, got shape (4, 4, 3) dtype float32; "
        "for floats in [0, 1] pass np.round(np.clip(a, 0, 1) * 255).astype(np.uint8)"
    ) in text
    assert "ValueError: image_baseline: the name 'image' is already used in this test" in text
    assert "shaderlab_tolerance has no effect here: the test made no image_baseline comparison" in text
    assert "def as_image" not in text  # the traceback ends at the user's call
    assert (
        downstream.path / "baselines" / "reference" / "test_misuse" / "test_same_name_twice" / "image.png"
    ).is_file()
    disabled = downstream.run("-p", "no:shaderlab")
    disabled.stdout.fnmatch_lines(["*fixture 'image_baseline' not found*"])
    assert disabled.ret != 0


def test_the_readme_example_runs(downstream, gpu_draws):
    needs_a_drawing_gpu(gpu_draws)
    from pathlib import Path

    from shaderlab.gl.programs import SHADER_DIR

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    section = readme[readme.index("## Image-diff tests in CI") :]
    example = section[section.index("```python\n") + len("```python\n") : section.index("```\n", 10)]
    assert len([line for line in example.splitlines() if line.strip()]) <= 10
    downstream.write(test_readme=example)
    (downstream.path / "my_unlit.glsl").write_text((SHADER_DIR / "unlit.glsl").read_text())
    downstream.run("--shaderlab-update").assert_outcomes(passed=2)
    downstream.run().assert_outcomes(passed=2)


def test_an_unreadable_baseline_fails_naming_it_and_the_update_replaces_it(downstream, key):
    downstream.write(
        test_corrupt="""
        from images import gradient

        def test_corrupt(image_baseline):
            image_baseline(gradient())
    """
    )
    broken = downstream.baseline_dir(key, "test_corrupt", "test_corrupt") / "image.png"
    broken.parent.mkdir(parents=True)
    broken.write_bytes(b"\x89PNG\r\n\x1a\n truncated by a full disk")
    result = downstream.run()
    result.assert_outcomes(failed=1)
    text = output(result)
    assert "shaderlab: unreadable baseline for test_corrupt.py::test_corrupt · image" in text
    assert "image.png: is not a readable PNG" in text
    assert (
        f"replace it with: {command_prefix()}python -m pytest --shaderlab-update test_corrupt.py::test_corrupt" in text
    )
    downstream.run("--shaderlab-update").assert_outcomes(passed=1)
    assert (read_png(broken) == gradient()).all()
    downstream.run().assert_outcomes(passed=1)


def test_a_foreign_report_folder_is_refused_and_a_failed_report_write_fails_the_run(downstream, key):
    downstream.write(
        test_one="""
        from images import gradient

        def test_one(image_baseline):
            image_baseline(gradient())
    """
    )
    downstream.baseline(key, "test_one", "test_one", gradient())
    site = downstream.path / "site"
    site.mkdir()
    (site / "index.html").write_text("<p>the user's own page</p>")
    refused = downstream.run("--shaderlab-report", "site")
    assert refused.ret == 4  # a usage error, before any test ran
    assert "site holds index.html but is not a shaderlab report folder" in output(refused)
    assert (site / "index.html").read_text() == "<p>the user's own page</p>"

    downstream.run("--shaderlab-report", "report").assert_outcomes(passed=1)
    assert downstream.run("--shaderlab-report", "report").ret == 0  # its own folder: cleared and rewritten

    (downstream.path / "conftest.py").write_text(
        "import shaderlab.testing.report as report\n\n"
        "def full_disk(*args, **kwargs):\n"
        "    raise OSError(28, 'No space left on device')\n\n"
        "report.write = full_disk\n"
    )
    full = downstream.run("--shaderlab-report", "report")
    full.assert_outcomes(passed=1)
    assert full.ret == 1
    assert "ERROR: could not write the report into" in output(full) and "No space left on device" in output(full)


def test_without_gl_the_header_says_why_and_a_named_key_still_works(downstream):
    downstream.write(
        test_nogl="""
        from images import gradient

        def test_driver_keyed(image_baseline):
            image_baseline(gradient())

        def test_named_key(image_baseline):
            image_baseline(gradient(), key="reference")
    """
    )
    downstream.baseline("reference", "test_nogl", "test_named_key", gradient())
    result = downstream.run(env={"SHADERLAB_BACKEND": "no-such-backend"})
    result.assert_outcomes(passed=1, failed=1)
    text = output(result)
    header = "shaderlab: no environment key, because no GL context could be made (ValueError: unknown GL backend"
    assert text.count(header) == 2  # the header, and the failure of the driver-keyed test
    assert "image_baseline(..., key='name') stores baselines that do not depend on the driver" in text

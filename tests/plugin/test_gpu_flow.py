"""The plugin where the GPU renders: a baseline per driver key (drivers may give different
pixels for the same scene, so each has its own), the reference renderer as the oracle
(with the user's own programs), and pytest-xdist."""

from __future__ import annotations

import os

import numpy as np

from .conftest import key_of, needs_a_drawing_gpu, output, printed_command, read_png

SPHERE = """
from shaderlab import shapes
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene


def sphere():
    p, f = shapes.icosphere(1)
    return Scene(meshes=(Mesh(positions=p, faces=f, material=Material(color=(0.9, 0.5, 0.2))),),
                 lights=(PointLight(position=(2, 3, 4)),), camera=Camera.look_at(eye=(0.3, 0.4, 2.6)))
"""


def test_a_different_driver_key_picks_its_own_baseline(downstream):
    downstream.write(
        scenes=SPHERE,
        test_gpu="""
        from scenes import sphere, RenderOptions

        def test_sphere(shaderlab_renderer, image_baseline):
            options = RenderOptions(width=40, height=40, shading="gouraud", profile=shaderlab_renderer.profile)
            image_baseline(shaderlab_renderer.render(sphere(), options))
    """,
    )
    here = os.environ.get("GALLIUM_DRIVER")
    other = {"GALLIUM_DRIVER": "llvmpipe" if here == "softpipe" else "softpipe"}

    first = downstream.run("--shaderlab-update")
    first.assert_outcomes(passed=1)
    mine = downstream.baseline_dir(key_of(first), "test_gpu", "test_sphere") / "image.png"
    assert mine.is_file()

    missing = downstream.run(env=other)
    missing.assert_outcomes(failed=1)
    other_key = key_of(missing)
    assert other_key != key_of(first)
    assert f"environment key: {other_key} (" in output(missing)
    command = printed_command(missing, "create it with:")
    backend = f"SHADERLAB_BACKEND={os.environ['SHADERLAB_BACKEND']} " if os.environ.get("SHADERLAB_BACKEND") else ""
    assert command == (
        f"GALLIUM_DRIVER={other['GALLIUM_DRIVER']} {backend}python -m pytest --shaderlab-update "
        f"test_gpu.py::test_sphere"
    )
    downstream.run_command(command).assert_outcomes(passed=1)
    theirs = downstream.baseline_dir(other_key, "test_gpu", "test_sphere") / "image.png"

    differing = int((np.abs(read_png(mine).astype(int) - read_png(theirs).astype(int)).max(axis=2) > 0).sum())
    print(f"{key_of(first)} vs {other_key}: {differing} of 1600 pixels differ")  # both draw it alike now
    downstream.run().assert_outcomes(passed=1)
    downstream.run(env=other).assert_outcomes(passed=1)

    from PIL import Image

    altered = read_png(theirs).copy()
    altered[..., :3] = 255 - altered[..., :3]
    Image.fromarray(altered).save(theirs)  # the other driver really reads its own file
    downstream.run(env=other).assert_outcomes(failed=1)
    downstream.run().assert_outcomes(passed=1)


def test_the_reference_is_the_oracle_with_the_users_programs(downstream, gpu_draws):
    needs_a_drawing_gpu(gpu_draws)
    from shaderlab.gl.programs import SHADER_DIR

    source = (SHADER_DIR / "unlit.glsl").read_text()
    buggy = source.replace(
        "shaded = color * sample_color_texture(v_uv);",
        "shaded = color * sample_color_texture(v_uv) * (gl_FragCoord.x < 24.0 ? 1.0 : 0.97);",
    )
    assert buggy != source
    (downstream.path / "my_unlit.glsl").write_text(buggy)
    downstream.write(
        scenes=SPHERE,
        test_oracle="""
        from pathlib import Path

        from shaderlab import reference
        from shaderlab.testing.plugin import assert_frames_match
        from scenes import sphere, RenderOptions

        MINE = {"unlit": str(Path(__file__).parent / "my_unlit.glsl")}

        def test_phong_matches(assert_matches_reference):
            report = assert_matches_reference(sphere(), RenderOptions(width=48, height=48, shading="phong"))
            assert report.passed and report.color_tolerance == 2

        def test_my_unlit(assert_matches_reference):
            assert_matches_reference(sphere(), RenderOptions(width=48, height=48, shading="unlit"), programs=MINE)

        def helper(renderer, options):       # as a project's own helper (tests/conftest.py's assert_parity)
            gpu = renderer.render(sphere(), options)
            return assert_frames_match(gpu, reference.render(sphere(), options), name="helper")

        def test_helper(shaderlab_renderer):
            options = RenderOptions(width=48, height=48, shading="gouraud", profile=shaderlab_renderer.profile)
            assert helper(shaderlab_renderer, options).passed
    """,
    )
    result = downstream.run("--shaderlab-report", "report", "--shaderlab-report-passing")
    result.assert_outcomes(passed=2, failed=1)
    result.stdout.fnmatch_lines(
        [
            "*GPU and reference differ: test_oracle.py::test_my_unlit · programs",
            "  environment key: * (driver *",
            "  coverage mismatches: 0 outside ambiguous, 0 inside",
            "  triangle_id mismatches: 0 outside ambiguous, 0 inside",
            "*FAILED: first differing stage is color",
        ]
    )
    records = {r["nodeid"].split("::")[1]: r for r in downstream.summary()["comparisons"]}
    assert {k: r["status"] for k, r in records.items()} == {
        "test_my_unlit": "failed",
        "test_phong_matches": "passed",
        "test_helper": "passed",
    }
    assert records["test_phong_matches"]["metrics"]["id_mismatch"] == 0
    assert sorted(records["test_phong_matches"]["images"]) == ["ambiguity", "diff", "gpu", "reference"]  # passing too
    listed = (downstream.path / "report" / "failed-images.txt").read_text().splitlines()
    assert len(listed) == 4 and all("test_my_unlit" in line for line in listed)  # the failed ones only
    mine = records["test_my_unlit"]
    assert mine["metrics"]["first_failure"] == "color" and mine["metrics"]["id_mismatch"] == 0
    images = {role: read_png(path) for role, path in mine["images"].items()}
    assert sorted(images) == ["ambiguity", "diff", "gpu", "reference"]
    covered = (images["reference"][..., :3] > 0).any(axis=2)
    changed = np.abs(images["gpu"].astype(int) - images["reference"].astype(int)).max(axis=2) > 0
    assert changed[:, :24].sum() == 0 and changed[:, 24:][covered[:, 24:]].mean() > 0.9  # only the right half
    overlay = images["ambiguity"]
    red = (overlay == (255, 0, 0)).all(axis=2)
    cyan = (overlay == (0, 230, 255)).all(axis=2)
    assert red.sum() > 100 and not red[:, :24].any() and cyan.sum() > 0 and not (red & cyan).any()


def test_two_xdist_workers_write_distinct_files_and_one_report(downstream):
    downstream.write(
        test_many="""
        import pytest
        from images import gradient, shift

        @pytest.mark.parametrize("k", range(8))
        def test_many(image_baseline, k):
            image = gradient()
            image[k, k] = (k * 30, 0, 0) if k >= shift() else (255, 255, 255)
            image_baseline(image, name=f"picture{k}")
    """
    )
    update = downstream.run("-n", "2", "--shaderlab-update")
    update.assert_outcomes(passed=8)
    key = None
    for k in range(8):
        folder = next((downstream.path / "baselines").glob(f"*/test_many/test_many[[]{k}]"))
        key = folder.parent.parent.name
        stored = read_png(folder / f"picture{k}.png")
        assert stored[k, k].tolist() == [k * 30, 0, 0] and sorted(p.name for p in folder.iterdir()) == [
            f"picture{k}.png"
        ]

    result = downstream.run("-n", "2", "--shaderlab-report", "report", "-v", env={"DOWNSTREAM_SHIFT": 4})
    result.assert_outcomes(passed=4, failed=4)
    text = output(result)
    assert "[gw0]" in text and "[gw1]" in text
    summary = downstream.summary()
    assert summary["totals"]["comparisons"] == 8 and summary["totals"]["failed"] == 4
    assert summary["environment"]["slug"] == key
    failed = [r for r in summary["comparisons"] if r["status"] == "failed"]
    assert sorted(r["name"] for r in failed) == ["picture0", "picture1", "picture2", "picture3"]
    for r in failed:
        k = int(r["name"][-1])
        obtained = read_png(r["images"]["obtained"])
        assert obtained[k, k].tolist() == [255, 255, 255] and read_png(r["images"]["expected"])[k, k, 0] == k * 30
    listed = (downstream.path / "report" / "failed-images.txt").read_text().splitlines()
    assert len(listed) == len(set(listed)) == 12
    assert list((downstream.path / "report").glob("*.html")) == [downstream.path / "report" / "index.html"]

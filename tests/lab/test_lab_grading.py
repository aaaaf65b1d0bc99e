"""The grader's parts: the reference-side functions that reproduce each exercise's
computation equal the reference's own (so a mistake is the one thing changed), compile
errors name the student's file and line, a driver that cannot draw is not blamed on the
student, and hints are not guessed where the evidence does not point at a mistake."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import derived
from shaderlab.lab import EXERCISES, DriverProblem, Grader
from shaderlab.lab.exercises import bilinear, common, flat, gouraud, mipmap, normalmap, reflect, shadow, transform
from shaderlab.lab.grading import Case
from shaderlab.reference import environment, shading, texture
from shaderlab.reference.render import texture_lookups
from shaderlab.scene import Camera, Frame

from .conftest import SOLUTIONS


def contexts(name: str, view: str, profile: str = "llvmpipe"):
    ex = EXERCISES[name]
    return [Case(ex, s, profile).context(ex.view(view)) for s in ex.scenes()]


# --- The reproductions are the reference's own arithmetic when no mistake is made --------------------


def test_lighting_is_the_reference_phong_model():
    for ctx in contexts("phong", "colour"):
        s = ctx.surface
        assert np.allclose(common.phong_shade(s), shading.shade_phong(s), atol=1e-12)


def test_an_unknown_lighting_mistake_is_an_error_not_the_correct_image():
    s = contexts("phong", "colour")[0].surface
    with pytest.raises(ValueError, match="no lighting mistake 'reflect-sgn'"):
        common.phong_shade(s, mistake="reflect-sgn")
    assert not np.allclose(common.phong_shade(s, mistake="reflect-sign"), common.phong_shade(s))


def test_gouraud_and_phong_outputs_are_the_reference_modes():
    for view, shade, variant in (
        ("gouraud", shading.shade_gouraud, gouraud.gouraud_variant),
        ("phong", shading.shade_phong, gouraud.phong_variant),
    ):
        for ctx in contexts("gouraud", view):
            assert np.allclose(variant(ctx.surface), shade(ctx.surface), atol=1e-12)


def test_bilinear_and_nearest_are_the_reference_filters():
    for ctx in contexts("bilinear", "bilinear"):
        s = ctx.exact
        which, uv, _ = texture_lookups(s, "texture")
        t = ctx.scene.meshes[0].material.texture
        level = derived.texture_levels(t)[0]
        assert np.allclose(
            bilinear.bilinear(level, uv[:, 0], uv[:, 1], t.wrap),
            texture.sample_bilinear(level, uv[:, 0], uv[:, 1], t.wrap),
            atol=1e-12,
        )
        assert np.array_equal(
            bilinear.nearest(level, uv[:, 0], uv[:, 1], t.wrap),
            texture.sample_nearest(level, uv[:, 0], uv[:, 1], t.wrap),
        )


def test_level_of_detail_and_trilinear_are_the_reference_ones():
    for ctx in contexts("mipmap", "colour"):
        s = ctx.exact
        _, lod = texture_lookups(s, "texture")[1:]
        assert np.allclose(mipmap.level_view(s)[:, 0], (np.clip(lod, -4, 12) + 4) / 16, atol=1e-12)
        assert np.allclose(mipmap.colour_view(s), shading.shade_unlit(s), atol=1e-12)


def test_shadow_visibility_is_the_reference_one():
    for ctx in contexts("shadow", "colour"):
        s = ctx.surface
        expected = s.visibility()
        for k in range(len(ctx.scene.lights)):
            assert np.array_equal(shadow.visibility(s, k), expected[:, k])


def test_normal_map_and_flat_reproductions_are_the_reference_ones():
    for ctx in contexts("normalmap", "colour"):
        assert np.allclose(normalmap.perturbed(ctx.surface), ctx.surface.shading_normal, atol=1e-12)
    for ctx in contexts("flat", "colour"):
        assert np.allclose(flat.flat_variant(ctx.surface), shading.shade_flat(ctx.surface), atol=1e-12)


def test_the_reflect_reproduction_is_the_reference_environment():
    """The exercise's directions and image (which its mistakes vary) are reference/environment.py's
    on every public scene, and those scenes reach inside the glass and past the critical angle."""
    inside = tir = 0
    for ctx in contexts("reflect", "colour"):
        s = ctx.surface
        r, t, fresnel, k = reflect.directions(s)
        want = environment.environment_directions(s.position, s.shading_normal, s.eye, s.material["ior"])
        for got, expected in zip((r, t, fresnel, k), want):
            assert np.allclose(got, expected, atol=1e-12)
        assert np.allclose(reflect.colour(s), shading.shade_phong(s), atol=1e-12)
        inside += int((shading.dot(s.shading_normal, s.eye - s.position) < 0).sum())
        tir += int((k < 0).sum())
    assert inside > 1000 and tir > 1000


def test_camera_parameters_round_trip():
    for lab_scene in EXERCISES["transform"].scenes():
        cam = lab_scene.scene.camera
        c = transform.camera_parameters(cam)
        again = Camera.look_at(c["eye"], c["target"], c["up"], c["fov_y"], c["near"], c["far"], c["aspect"])
        assert np.allclose(again.view, cam.view, atol=1e-12) and np.allclose(
            again.projection, cam.projection, atol=1e-12
        )
    with pytest.raises(ValueError, match="perspective camera"):
        transform.camera_parameters(Camera())


# --- Errors ---------------------------------------------------------------------------------------------


def test_a_compile_error_names_the_students_file_and_line(graders, tmp_path):
    lines = (SOLUTIONS / "phong.glsl").read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if "return ka * color * radiance;" in line)
    lines[k] = "    return ka * colour * radiance;"  # an undeclared name
    path = tmp_path / "my_phong.glsl"
    path.write_text("\n".join(lines) + "\n")
    result = graders("phong").grade(path)
    assert result.score == 0.0 and result.first_failure == ("compile", None, None)
    assert f"{path}:{k + 1}(" in result.error and "colour" in result.error
    assert result.diagnoses[0].stage == "compile"


def test_a_broken_interface_is_reported_not_raised(graders, tmp_path):
    text = (SOLUTIONS / "phong.glsl").read_text()
    path = tmp_path / "phong.glsl"
    path.write_text(
        text.replace(
            "layout(location = 1) out int frag_triangle_id;", "layout(location = 1) out float frag_triangle_id;"
        ).replace("frag_triangle_id = triangle_offset + gl_PrimitiveID;", "frag_triangle_id = 0.0;")
    )
    result = graders("phong").grade(path)
    assert result.score == 0.0
    assert result.first_failure[0] == "coverage"
    assert result.diagnoses[0].hint.startswith("Coverage comes from")


def test_a_driver_that_cannot_draw_is_not_blamed_on_the_student(lab_renderer, monkeypatch):
    grader = Grader(EXERCISES["flat"], EXERCISES["flat"].scenes()[:1], renderer=lab_renderer)

    def draws_nothing(scene, options):
        n = (options.height, options.width)
        return Frame(
            color=np.zeros(n + (4,), np.uint8), depth=np.ones(n, np.float32), triangle_id=np.full(n, -1, np.int32)
        )

    monkeypatch.setattr(lab_renderer, "render", draws_nothing)
    with pytest.raises(DriverProblem, match="does not draw scene"):
        grader.grade(SOLUTIONS / "flat.glsl")


def test_a_missing_file_is_a_clear_error(graders, tmp_path):
    from shaderlab.lab import LabError

    with pytest.raises(LabError, match="no such file"):
        graders("flat").grade(tmp_path / "nope.glsl")


# --- Hints are given where the evidence is, and only there ------------------------------------------------


def edited(tmp_path, name, *changes):
    text = (SOLUTIONS / f"{name}.glsl").read_text()
    for old, new in changes:
        assert text.count(old) == 1
        text = text.replace(old, new)
    path = tmp_path / f"{name}.glsl"
    path.write_text(text)
    return path


def test_an_unwritten_term_gets_its_todo_not_a_mistake(graders, tmp_path):
    """The specular term still the starter's (zero) looks like v pointing the wrong way in a
    Phong scene; the headlight scene and the Blinn-Phong scene rule that out."""
    path = edited(
        tmp_path,
        "phong",
        (
            "    if (n_dot_l <= 0.0) return vec3(0.0);   // the light is behind the surface\n"
            "    vec3 r = reflect(-l, n);\n    vec3 h = normalize(l + v);\n"
            "    float cosine = blinn_phong == 1 ? dot(n, h) : dot(r, v);\n"
            "    return ks * pow(max(cosine, 0.0), shininess) * radiance;",
            "    return vec3(0.0);",
        ),
    )
    result = graders("phong").grade(path)
    assert result.score == 40.0 and result.mistakes == []
    assert [d.stage for d in result.diagnoses] == ["specular"] and result.diagnoses[0].hint.startswith("TODO 3")


def test_two_mistakes_the_first_is_named_first(graders, tmp_path):
    path = edited(
        tmp_path,
        "phong",
        ("vec3 r = reflect(-l, n);", "vec3 r = reflect(l, n);"),
        ("return kd * color * radiance * max(n_dot_l, 0.0);", "return kd * color * radiance * n_dot_l;"),
    )
    result = graders("phong").grade(path)
    assert result.mistakes == ["diffuse-max"]  # the specular one comes when diffuse is fixed
    assert 0 < result.score < 40


def test_scores_add_up_per_scene_and_stage(graders):
    result = graders("shadow").grade(SOLUTIONS / "shadow.glsl")
    assert result.possible == 100 * len(result.scenes)
    assert [s.points for s in result.scenes] == [100.0] * len(result.scenes)


def test_hints_outside_the_known_mistakes_point_at_the_symptom(graders, tmp_path):
    """pow of a negative base (a NaN, stored as black) is not blamed on the ambient term's
    TODO, a program that discards everything is not told to restore gl_Position; the
    starter, black all over, still gets its TODO."""
    from shaderlab.lab.grading import BLACK_WHERE_LIT, NOTHING_DRAWN

    grader = graders("phong")
    nan = grader.grade(
        edited(
            tmp_path,
            "phong",
            ("pow(max(cosine, 0.0), shininess)", "pow(cosine, shininess)"),
        )
    )
    assert nan.score < 100 and nan.diagnoses
    first = nan.diagnoses[0]
    # pow of a negative base is undefined in GLSL: llvmpipe gives NaN (stored as black), and
    # the symptom's hint; softpipe gives |x|^y, a highlight on the dark side, and the hint of
    # the TODO that computes it. Either way, never the ambient term's.
    assert first.hint == BLACK_WHERE_LIT or (first.stage == "specular" and first.mistake is None), first
    (tmp_path / "d").mkdir()
    nothing = grader.grade(
        edited(
            tmp_path / "d",
            "phong",
            ("    frag_color = vec4(clamp(lit", "    discard;\n    frag_color = vec4(clamp(lit"),
        )
    )
    assert nothing.score == 0 and nothing.diagnoses[0].hint == NOTHING_DRAWN
    starter = grader.grade(EXERCISES["phong"].starter)
    assert all(d.hint not in (BLACK_WHERE_LIT, NOTHING_DRAWN) for d in starter.diagnoses)


def test_a_result_shows_in_a_notebook_as_its_feedback_page(graders, tmp_path):
    import base64
    import html
    import io
    import re

    from PIL import Image

    from shaderlab.lab.feedback import write_html
    from shaderlab.lab.staff import load_mistakes

    edit = load_mistakes(SOLUTIONS / "mistakes.toml")["phong"][0]
    mine = tmp_path / "phong.glsl"
    mine.write_text(edit.apply((SOLUTIONS / "phong.glsl").read_text()))
    result = graders("phong").grade(mine)
    shown = result._repr_html_()
    assert f"Score: {result.score:g} / 100" in shown and 0 < result.score < 100
    assert result.diagnoses and all(html.escape(d.hint) in shown for d in result.diagnoses)
    # one implementation: the notebook's HTML is the page lab check --html writes, pictures inline
    page = write_html(result, tmp_path / "page")
    srcs = re.findall(r"<img src='([^']*)'", shown)
    files = re.findall(r"<img src='([^']*)'", page.read_text())
    assert len(srcs) == len(files) >= len(result.scenes)
    unsourced = re.compile(r"<img src='[^']*'")
    assert unsourced.sub("<img", shown) in unsourced.sub("<img", page.read_text())
    for src, name in zip(srcs, files):
        inline = Image.open(io.BytesIO(base64.b64decode(src.removeprefix("data:image/png;base64,"))))
        assert np.array_equal(np.asarray(inline), np.asarray(Image.open(page.parent / name)))
    # and it is this result's: the solution's says 100 and gives no hint, a compile error shows the error
    solved = graders("phong").grade(SOLUTIONS / "phong.glsl")._repr_html_()
    assert "Score: 100 / 100" in solved and not any(html.escape(d.hint) in solved for d in result.diagnoses)
    broken = tmp_path / "broken" / "phong.glsl"
    broken.parent.mkdir()
    broken.write_text(mine.read_text().replace("void main()", "void main() { nonsense }", 1))
    failed = graders("phong").grade(broken)
    assert failed.error and html.escape(failed.error) in failed._repr_html_()
    assert "does not compile" in failed._repr_html_()


@pytest.mark.parametrize(
    "text, message",
    [
        ("flat = 3\n", r"flat must be \[\[flat\]\] tables"),
        ("flat = [1, 2]\n", r"\[\[flat\]\] #1 needs exactly the keys"),
        ('[[flat]]\nmistake = "x"\nfind = 1\nreplace = "y"\n', r"#1: mistake, find and replace must be strings"),
    ],
)
def test_a_malformed_mistakes_file_is_refused_naming_the_file(tmp_path, text, message):
    # a value where the tables belong used to escape as a bare TypeError
    from shaderlab.lab.grading import LabError
    from shaderlab.lab.staff import load_mistakes

    path = tmp_path / "mistakes.toml"
    path.write_text(text)
    with pytest.raises(LabError, match=f"mistakes.toml: .*{message}"):
        load_mistakes(path)

"""Loading GLSL programs from shaders/: one file per program, stages in
`#if defined VERTEX_SHADER` / `FRAGMENT_SHADER` sections, `#include "file.glsl"` from
shaders/include, defines passed in. `#line` directives keep every line's own number, so
a compile error names the GLSL file and line it came from.

The file is encoded in the line number (file k's line n is numbered k·LINE_BASE + n), not
in #line's source-string number, which Mesa does not apply to every message.

A program is named by its file stem ("unlit") or given as a path to a .glsl file: that is
how a user's file replaces one of ours.

On a driver that drops draws whose fragment stage reads gl_PrimitiveID without a geometry
stage (softpipe; gl/probes.py finds out: Capabilities.geometry_passthrough), programs
without one get a pass-through geometry stage that copies every vertex output and writes
gl_PrimitiveID (`passthrough_geometry_stage`).
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

import moderngl

from shaderlab import shaders
from shaderlab.gl.probes import Capabilities
from shaderlab.registry import PRIMITIVES

SHADER_DIR = Path(shaders.__path__[0])  # the package's folder: installed as files, never zipped
"""shaderlab.shaders, a package of .glsl files (installed unzipped, so a directory)."""
INCLUDE_DIR = SHADER_DIR / "include"
DEFAULT_VERSION = "#version 330 core"
LINE_BASE = 100_000
STAGES = ("VERTEX_SHADER", "TESS_CONTROL_SHADER", "TESS_EVALUATION_SHADER", "GEOMETRY_SHADER", "FRAGMENT_SHADER")
STAGE_NAMES = {
    "VERTEX_SHADER": "vertex",
    "TESS_CONTROL_SHADER": "tessellation control",
    "TESS_EVALUATION_SHADER": "tessellation evaluation",
    "GEOMETRY_SHADER": "geometry",
    "FRAGMENT_SHADER": "fragment",
}
REQUIRED_STAGES = ("VERTEX_SHADER", "FRAGMENT_SHADER")

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_VERSION = re.compile(r"^\s*#\s*version\b")
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C1234: ..."; others "ERROR: 0:12: ..."
_LOG_LINE = re.compile(r"(?P<pre>^|ERROR:\s*|WARNING:\s*)(?P<file>\d+)[:(](?P<line>\d+)\)?(?P<rest>.*)$")


_DIRECTIVE = re.compile(r"^\s*#\s*(if|ifdef|ifndef|elif|else|endif|define|undef)\b(.*)$")
_OUT = re.compile(
    r"^\s*(?:layout\s*\((?P<layout>[^)]*)\)\s*)?(?P<pre>(?:(?:flat|smooth|noperspective|centroid|"
    r"invariant|highp|mediump|lowp)\s+)*)out\s+(?P<post>(?:(?:flat|smooth|noperspective|centroid|"
    r"highp|mediump|lowp)\s+)*)(?P<type>\w+)\s+(?P<names>[^;{}()]+);"
)
_OUT_BLOCK = re.compile(r"^\s*(?:layout\s*\([^)]*\)\s*)?(?:\w+\s+)*out\s+\w+\s*\{")
PASSTHROUGH_PREFIX = "shaderlab_vs_"

_LOG_NOISE = {
    "",
    "GLSL Compiler failed",
    "GLSL Linker failed",
    "vertex_shader",
    "geometry_shader",
    "fragment_shader",
    "tess_control_shader",
    "tess_evaluation_shader",
}


class ShaderError(RuntimeError):
    """A GLSL program that cannot be found, read or compiled; the message names the file
    and line of each error."""


def program_path(name: str | os.PathLike) -> Path:
    """The .glsl file of a program name (a file in shaders/) or of an explicit path."""
    p = Path(name)
    if p.suffix == ".glsl" or os.sep in str(name):
        if not p.is_file():
            raise ShaderError(f"shader file not found: {p}")
        return p
    p = SHADER_DIR / f"{name}.glsl"
    if not p.is_file():
        available = sorted(f.stem for f in SHADER_DIR.glob("*.glsl"))
        raise ShaderError(f"no shader program named {name!r} in {SHADER_DIR}; available: {', '.join(available)}")
    return p


def _display(path: Path) -> str:
    """A short name for messages: shaders/x.glsl for ours, the path as given otherwise."""
    try:
        return str(path.resolve().relative_to(SHADER_DIR.parent))
    except ValueError:
        return str(path)


class Source:
    """One stage's preprocessed source and the table of files its #line numbers refer to."""

    def __init__(self, path: Path, stage: str, defines: dict):
        self.files: list[Path] = []
        self.version = DEFAULT_VERSION
        body = self._expand(path, stack=())
        header = [self.version, f"#define {stage}"]
        # a define named after a GL extension is an #extension directive: GL_ARB_x = "require"
        header += [f"#extension {k} : {v}" for k, v in sorted(defines.items()) if k.startswith("GL_")]
        header += [f"#define {k} {v}".rstrip() for k, v in sorted(defines.items()) if not k.startswith("GL_")]
        self.text = "\n".join(header + body) + "\n"

    def _expand(self, path: Path, stack: tuple) -> list[str]:
        if path in stack:
            chain = " -> ".join(_display(p) for p in stack + (path,))
            raise ShaderError(f"#include cycle: {chain}")
        try:
            lines = path.read_text().splitlines()
        except OSError as exc:
            raise ShaderError(f"cannot read shader file {_display(path)}: {exc.strerror}") from exc
        index = len(self.files)
        self.files.append(path)
        out = [f"#line {index * LINE_BASE + 1}"]
        for number, line in enumerate(lines, start=1):
            m = _INCLUDE.match(line)
            if m:
                target = next((d / m.group(1) for d in (path.parent, INCLUDE_DIR) if (d / m.group(1)).is_file()), None)
                if target is None:
                    raise ShaderError(
                        f'{_display(path)}:{number}: #include "{m.group(1)}" not found '
                        f"(looked in {_display(path.parent)} and {_display(INCLUDE_DIR)})"
                    )
                out += self._expand(target, stack + (path,))
                out.append(f"#line {index * LINE_BASE + number + 1}")
            elif _VERSION.match(line):
                if stack:
                    raise ShaderError(
                        f"{_display(path)}:{number}: #version belongs in the program file, not an include"
                    )
                self.version = line.strip()
                out.append("")  # keep the numbering
            else:
                out.append(line)
        return out

    def explain(self, log: str) -> str:
        """Rewrite the compiler's "0:100012(5)" locations as "shaders/x.glsl:12(5)"."""
        out = []
        for raw in log.strip().splitlines():
            if raw.strip() in _LOG_NOISE or set(raw.strip()) == {"="}:
                continue
            m = _LOG_LINE.match(raw.strip())
            index, line = divmod(int(m.group("line")), LINE_BASE) if m else (len(self.files), 0)
            if m and index < len(self.files):
                out.append(f"{_display(self.files[index])}:{line}{m.group('rest')}")
            else:
                out.append(raw)
        return "\n".join(out)


def active_lines(text: str) -> list[str]:
    """The lines of preprocessed GLSL `text` that its #if / #ifdef / #elif / #else / #endif
    keep, given its #defines (what the compiler will see, comments and all)."""
    defined: dict[str, str] = {}
    stack: list[list[bool]] = []  # per open #if: [this branch taken, some branch taken]
    out = []
    for line in text.splitlines():
        m = _DIRECTIVE.match(line)
        live = all(taken for taken, _ in stack)
        if not m:
            if live:
                out.append(line)
            continue
        word, rest = m.group(1), m.group(2).split("//")[0].strip()
        if word in ("if", "ifdef", "ifndef"):
            cond = live and (_evaluate(rest, defined) if word == "if" else (rest in defined) == (word == "ifdef"))
            stack.append([cond, cond])
        elif word == "elif":
            outer = all(taken for taken, _ in stack[:-1])
            cond = outer and not stack[-1][1] and _evaluate(rest, defined)
            stack[-1] = [cond, stack[-1][1] or cond]
        elif word == "else":
            outer = all(taken for taken, _ in stack[:-1])
            stack[-1] = [outer and not stack[-1][1], True]
        elif word == "endif":
            stack.pop()
        elif live and word == "define":
            name, _, value = rest.partition(" ")
            defined[name] = value.strip()
        elif live and word == "undef":
            defined.pop(rest, None)
    return out


def _evaluate(expression: str, defined: dict) -> bool:
    """A #if condition: defined X, integers, macros with integer values, ! && || == != < >."""
    expression = re.sub(
        r"defined\s*\(\s*(\w+)\s*\)|defined\s+(\w+)",
        lambda m: "1" if (m.group(1) or m.group(2)) in defined else "0",
        expression,
    )
    expression = re.sub(r"[A-Za-z_]\w*", lambda m: defined.get(m.group(0), "0") or "0", expression)
    expression = expression.replace("&&", " and ").replace("||", " or ")
    expression = re.sub(r"!(?!=)", " not ", expression)
    if not re.fullmatch(r"[\d\s()<>=!andortn]*", expression):
        raise ShaderError(f"cannot evaluate the preprocessor condition {expression!r}")
    return bool(eval(expression, {"__builtins__": {}}))  # digits and operators only, checked above


def vertex_outputs(vertex_text: str) -> list[tuple[str, str, str, str]]:
    """The vertex stage's global `out` variables, as (layout, qualifiers, type, name)."""
    outputs, depth = [], 0
    for line in active_lines(vertex_text):
        code = line.split("//")[0]
        if depth == 0:
            if _OUT_BLOCK.match(code):
                raise ShaderError(
                    "the vertex stage writes an output block; the pass-through geometry stage "
                    "copies plain `out` variables only"
                )
            m = _OUT.match(code)
            if m:
                qualifiers = " ".join((m.group("pre") + m.group("post")).split())
                for name in m.group("names").split(","):
                    name = name.strip()
                    if not re.fullmatch(r"\w+", name):
                        raise ShaderError(
                            f"the vertex output {name!r} is an array or initialised; the pass-through "
                            f"geometry stage copies plain variables only"
                        )
                    outputs.append((m.group("layout") or "", qualifiers, m.group("type"), name))
        depth += code.count("{") - code.count("}")
    return outputs


def passthrough_geometry_stage(version: str, outputs, primitive: str = "triangles") -> str:
    """A geometry stage that emits each primitive of kind `primitive` (a PRIMITIVES name:
    its input must be what the draw call draws) unchanged, copies every vertex output
    (renamed PASSTHROUGH_PREFIX + name on the vertex side) and writes gl_PrimitiveID."""
    kind_in, kind_out, n = PRIMITIVES[primitive].geometry_layout
    lines = [
        version,
        "// shaderlab: a pass-through geometry stage that writes gl_PrimitiveID (gl/probes.py)",
        f"layout({kind_in}) in;",
        f"layout({kind_out}, max_vertices = {n}) out;",
    ]
    for layout, qualifiers, kind, name in outputs:
        prefix = (f"layout({layout}) " if layout else "") + (qualifiers + " " if qualifiers else "")
        lines += [f"{prefix}in {kind} {PASSTHROUGH_PREFIX}{name}[];", f"{prefix}out {kind} {name};"]
    lines += [
        "void main() {",
        f"    for (int i = 0; i < {n}; ++i) {{",
        "        gl_Position = gl_in[i].gl_Position;",
        "        gl_PrimitiveID = gl_PrimitiveIDIn;",
    ]
    lines += [f"        {name} = {PASSTHROUGH_PREFIX}{name}[i];" for _, _, _, name in outputs]
    lines += ["        EmitVertex();", "    }", "    EndPrimitive();", "}"]
    return "\n".join(lines) + "\n"


def load_program(
    ctx: moderngl.Context,
    name,
    defines: dict | None = None,
    varyings=(),
    geometry_passthrough: bool = False,
    primitive: str = "triangles",
) -> moderngl.Program:
    """Compile and link program `name` with `defines` in `ctx`, which must be current
    (`with ctx:`); raise ShaderError naming file and line. geometry_passthrough: give a
    program with neither a geometry nor a tessellation stage, whose fragment stage reads
    gl_PrimitiveID, a pass-through geometry stage (`passthrough_geometry_stage`) for the
    kind of primitive it will draw (`primitive`, a PRIMITIVES name)."""
    path = program_path(name)
    defines = dict(defines or {})
    text = path.read_text()
    for stage in REQUIRED_STAGES:
        if stage not in text:
            raise ShaderError(f"{_display(path)}: no `#if defined {stage}` section")
    sources = {stage: Source(path, stage, defines) for stage in STAGES if stage in text}
    geometry = None
    if (
        geometry_passthrough
        and set(sources) == set(REQUIRED_STAGES)
        and any("gl_PrimitiveID" in line.split("//")[0] for line in active_lines(sources["FRAGMENT_SHADER"].text))
    ):
        try:
            outputs = vertex_outputs(sources["VERTEX_SHADER"].text)
        except ShaderError as exc:
            raise ShaderError(f"{_display(path)}: {exc}") from None
        renames = {name: PASSTHROUGH_PREFIX + name for _, _, _, name in outputs}
        sources["VERTEX_SHADER"] = Source(path, "VERTEX_SHADER", {**defines, **renames})
        geometry = passthrough_geometry_stage(sources["VERTEX_SHADER"].version, outputs, primitive)

    def optional(stage):
        return sources[stage].text if stage in sources else None

    try:
        return ctx.program(
            vertex_shader=sources["VERTEX_SHADER"].text,
            tess_control_shader=optional("TESS_CONTROL_SHADER"),
            tess_evaluation_shader=optional("TESS_EVALUATION_SHADER"),
            geometry_shader=geometry or optional("GEOMETRY_SHADER"),
            fragment_shader=sources["FRAGMENT_SHADER"].text,
            varyings=varyings,
        )
    except moderngl.Error as exc:
        message = str(exc)
        stage = next((s for s in STAGES if s.lower() in message.lower()), "VERTEX_SHADER")
        if stage not in sources:
            raise ShaderError(
                f"{_display(path)}: the pass-through geometry stage does not link with it:\n{message.strip()}"
            ) from None
        if "link" in message.lower()[:200]:
            raise ShaderError(
                f"{_display(path)}: the program does not link:\n{sources[stage].explain(message)}"
            ) from None
        raise ShaderError(
            f"{_display(path)}: {STAGE_NAMES[stage]} stage does not compile:\n{sources[stage].explain(message)}"
        ) from None


UNIFORMS = {
    "mvp": "mat4",
    "model": "mat4",
    "normal_matrix": "mat3",
    "triangle_offset": "int",
    "mesh_id": "int",
    "color": "vec4",
    "material_color": "vec4",
    "material_ka": "float",
    "material_kd": "float",
    "material_ks": "float",
    "material_shininess": "float",
    "light_count": "int",
    "light_kind": "int[16]",
    "light_vector": "vec3[16]",
    "light_radiance": "vec3[16]",
    "light_attenuation": "vec3[16]",
    "light_axis": "vec3[16]",
    "light_cone": "vec2[16]",
    "eye_position": "vec3",
    "blinn_phong": "int",
    "srgb_output": "int",
    "color_texture": "sampler2D",
    "color_texture_wrap": "int",
    "normal_texture": "sampler2D",
    "normal_texture_wrap": "int",
    "environment_map": "samplerCube",
    "environment_background": "vec3",
    "material_reflectivity": "float",
    "material_transmission": "float",
    "material_ior": "float",
    "inverse_view_projection": "mat4",
    "viewport_size": "vec2",
    "shadow_atlas": "sampler2D|sampler2DShadow",
    "shadow_face_first": "int[16]",
    "shadow_face_count": "int[16]",
    "shadow_matrix": "mat4[24]",
    "shadow_tile": "ivec2[24]",
    "shadow_resolution": "int",
    "shadow_pcf_size": "int",
    "shadow_constant_bias": "float",
    "shadow_slope_bias": "float",
}
"""Every uniform the renderer sets (gl/passes.py), with its GLSL type: the interface a
replacement program must keep. tests/test_program_interface.py checks that our own
programs declare exactly these types."""

GL_TYPE_NAMES = {
    0x1404: "int",
    0x1406: "float",
    0x8B50: "vec2",
    0x8B51: "vec3",
    0x8B52: "vec4",
    0x8B53: "ivec2",
    0x8B54: "ivec3",
    0x8B55: "ivec4",
    0x8B5A: "mat2",
    0x8B5B: "mat3",
    0x8B5C: "mat4",
    0x8B5E: "sampler2D",
    0x8B62: "sampler2DShadow",
    0x8B60: "samplerCube",
    0x1405: "uint",
    0x8B56: "bool",
}


def uniform_type(uniform) -> str:
    """A moderngl Uniform's GLSL type as written in UNIFORMS: "vec3", "int[16]", ..."""
    name = GL_TYPE_NAMES.get(uniform.gl_type, f"GL type 0x{uniform.gl_type:04X}")
    return name + (f"[{uniform.array_length}]" if uniform.array_length > 1 else "")


def _declaration(glsl_type: str, name: str) -> str:
    """ "int[16]", "light_kind" -> "uniform int light_kind[16]" (alternatives joined by "or")."""
    return " or ".join(
        f"uniform {t.split('[')[0]} {name}" + (f"[{t.split('[')[1]}" if "[" in t else "") for t in glsl_type.split("|")
    )


def _fits(declared: str, expected: str) -> bool:
    """A declared uniform type the renderer can set as `expected` ("vec3[16]", "a|b"): the
    same type, and for an array at most as many elements (the compiler shortens an array
    indexed only by constants, and passes._set writes as many as it kept)."""
    base, _, length = declared.partition("[")
    for option in expected.split("|"):
        option_base, _, option_length = option.partition("[")
        if base == option_base and (int(length.rstrip("]") or 1) <= int(option_length.rstrip("]") or 1)):
            return True
    return False


def check_interface(program: moderngl.Program, name):
    """Refuse a (replacement) program that declares a uniform the renderer sets with
    another type than UNIFORMS says, which would otherwise fail deep inside moderngl
    (struct.error, a size mismatch) or draw garbage. Uniforms it does not use are left
    out (gl/passes.py skips them: a lab exercise may compute its transform itself)."""
    where = _display(program_path(name))
    for uniform, expected in UNIFORMS.items():
        member = program.get(uniform, None)
        if isinstance(member, moderngl.Uniform) and not _fits(uniform_type(member), expected):
            raise ShaderError(
                f"{where}: `{_declaration(uniform_type(member), uniform)}` should be "
                f"`{_declaration(expected, uniform)}`: the renderer sets it as that"
            )


class ProgramCache:
    """Programs compiled once per (name, defines) for one context, as the capabilities
    found by the probes (gl/probes.py; the renderer hands over each new record) say: with
    capabilities.geometry_passthrough, as for load_program, and then once per kind of
    primitive too (the pass-through stage's input is the draw mode's). Programs compiled
    under the other setting are kept apart, not reused."""

    def __init__(self, ctx: moderngl.Context, capabilities: Capabilities | None = None):
        self.ctx = ctx
        self.capabilities = Capabilities() if capabilities is None else capabilities
        self.programs: dict = {}

    @property
    def geometry_passthrough(self) -> bool:
        """capabilities.geometry_passthrough. Setting it replaces this cache's record with
        one that says so (how tests force the pass-through stage on a driver without
        the need; the renderer's own record is left as probed)."""
        return self.capabilities.geometry_passthrough

    @geometry_passthrough.setter
    def geometry_passthrough(self, on: bool):
        self.capabilities = dataclasses.replace(self.capabilities, geometry_passthrough=bool(on))

    def get(self, name, defines: dict | None = None, primitive: str = "triangles") -> moderngl.Program:
        PRIMITIVES.check(primitive, "primitive")
        passthrough = self.capabilities.geometry_passthrough
        key = (str(name), tuple(sorted((defines or {}).items())), primitive if passthrough else None)
        if key not in self.programs:
            program = load_program(self.ctx, name, defines, geometry_passthrough=passthrough, primitive=primitive)
            check_interface(program, name)  # a user's file, or ours (which always passes)
            self.programs[key] = program
        return self.programs[key]

    def release(self):
        for p in self.programs.values():
            p.release()
        self.programs.clear()

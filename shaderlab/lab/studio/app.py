"""The studio's web app: a Starlette application that watches the student's file, grades
each save in the background (worker.Worker, `lab check`'s Grader in a child process) and
tells the page, which fetches the state, the pictures and the values at a pixel.

Nothing is served without the token (in the URL printed at start, then a cookie of this
port; a POST must carry it in a header, so another site cannot make the browser post),
nor to a Host header other than this server's own (no DNS rebinding), and nothing but the
page's own files and the student's one file: every other path is a 404.

    GET  /?token=T                 the page (sets the cookie)
    GET  /static/...               the page's script, style and the vendored CodeMirror
    GET  /api/state                score, stage table, hints, scenes (JSON)
    GET  /api/events               server-sent events: {"version", "busy"} on every change
    GET  /api/source               the student's file; POST {"text"} writes it (atomically)
    GET  /api/picture/S/K/KIND.png scene S, stage K: student | reference | heat
    GET  /api/pixel?scene=S&x=X&y=Y every view's values at a pixel, on both sides
    POST /api/orbit {"scene", "azimuth", "elevation"}   re-render scene S from a turned camera
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import json
import os
from http.cookies import SimpleCookie
from pathlib import Path

from shaderlab.extras import require
from shaderlab.io.atomic import write_text
from shaderlab.lab.sandbox import MEMORY_MB, SECONDS
from shaderlab.lab.studio.worker import GRADED, CourseWorker, Snapshot, Worker

STATIC = Path(__file__).parent / "static"
POLL = 0.25
"""Seconds between two looks at the student's file (its size, mtime and inode): any editor's
save is seen, one that writes in place or one that renames a new file over it."""

MAX_SOURCE = 1 << 20
"""The largest file the in-page editor may save (bytes)."""

KEEPALIVE = 10.0
"""Seconds between two comments on an idle event stream (proxies and browsers keep it open)."""


def signature(path: Path):
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size, st.st_ino)


class Studio:
    """One exercise and one student's file: the latest grade, the orbited cameras, and the
    version the page follows."""

    def __init__(
        self,
        exercise,
        path: Path,
        backend: str | None = None,
        seconds: float | None = None,
        memory_mb: int | None = None,
    ):
        from shaderlab.lab.model import EXERCISES

        self.exercise = exercise
        self.path = Path(path).resolve()  # the file itself, also when given through a link
        self.worker: Worker | CourseWorker
        if exercise.name in EXERCISES and EXERCISES[exercise.name] is exercise:
            self.worker = Worker(  # None: lab check's defaults
                exercise.name, backend, seconds or SECONDS, MEMORY_MB if memory_mb is None else memory_mb
            )
        else:  # a Python exercise of the course
            self.worker = CourseWorker(exercise.name, seconds)
        self.version = 0
        self.busy = False
        self.snapshot: Snapshot | None = None
        self.orbits: dict = {}  # {scene index: (azimuth, elevation)}
        self.orbit_error = ""
        self._wanted = False
        self._seen = None
        self._changed = asyncio.Event()
        self._tasks: list = []

    # --- the background work ---------------------------------------------------------------
    def _notify(self):
        self.version += 1
        self._changed.set()
        self._changed = asyncio.Event()

    async def start(self):
        self._seen = signature(self.path)
        self._tasks = [asyncio.create_task(self._watch())]
        self.request_grade()

    async def stop(self):
        for task in self._tasks:
            task.cancel()
        await asyncio.to_thread(self.worker.stop)

    async def _watch(self):
        while True:
            await asyncio.sleep(POLL)
            seen = signature(self.path)
            if seen != self._seen:
                self._seen = seen
                self.request_grade()

    def request_grade(self):
        """Grade the file as it is now; saves during a grade coalesce into one more grade."""
        self._wanted = True
        if not self.busy:
            self.busy = True
            self._tasks.append(asyncio.create_task(self._grade_loop()))
            self._notify()

    async def _grade_loop(self):
        try:
            while self._wanted:
                self._wanted = False
                if not self.path.is_file():
                    from shaderlab.lab.studio.worker import REFUSED, Snapshot

                    self.snapshot = Snapshot(status=REFUSED, text=f"{self.path}: no such file (waiting for it)")
                else:
                    self.snapshot = await asyncio.to_thread(self.worker.grade, self.path, self.orbits)
                self.orbit_error = ""
                self._notify()
        finally:
            self.busy = False
            self._notify()

    async def orbit(self, scene: int, azimuth: float, elevation: float):
        self.orbits[scene] = (azimuth, elevation)
        snap = self.snapshot
        if snap is None or snap.status != GRADED:
            return  # drawn at the next grade that compiles
        if not (azimuth or elevation):
            snap.orbited.pop(scene, None)
        else:
            status, value = await asyncio.to_thread(self.worker.orbit, self.path, {scene: (azimuth, elevation)})
            if status == "ok":
                snap.orbited.update(value)
                self.orbit_error = ""
            else:
                self.orbit_error = value
        self._notify()

    # --- what the page reads -----------------------------------------------------------------
    def scene_view(self, index: int):
        snap = self.snapshot
        if snap is None:
            raise LookupError("nothing has been graded yet")
        return snap.orbited.get(index, snap.scenes[index])

    def state(self) -> dict:
        ex = self.exercise
        out: dict = {
            "version": self.version,
            "busy": self.busy,
            "exercise": {"name": ex.name, "title": ex.title, "summary": ex.summary},
            "file": str(self.path),
            "language": "python" if self.path.suffix == ".py" else "glsl",
            "orbit_error": self.orbit_error,
        }
        snap = self.snapshot
        if snap is None:
            return {**out, "status": "starting", "text": "starting the grader..."}
        out.update(
            {
                k: getattr(snap, k)
                for k in ("status", "text", "score", "error", "error_lines", "driver", "seconds", "stages", "hints")
            }
        )
        out["first_failure"] = snap.first_failure
        out["rows"] = snap.rows
        out["scenes"] = []
        for k in range(len(snap.scenes)):
            v = self.scene_view(k)
            out["scenes"].append(
                {
                    "index": k,
                    "name": v.name,
                    "azimuth": v.azimuth,
                    "elevation": v.elevation,
                    "cells": v.cells,
                    "focus": v.focus,
                    "pictured": [c["stage"] for c in v.cells if c["stage"] in v.pictures],
                    "width": v.size[0],
                    "height": v.size[1],
                }
            )
        return out

    def pixel(self, index: int, x: int, y: int) -> dict:
        from shaderlab.conventions import DEPTH_MAX

        v = self.scene_view(index)
        width, height = v.size
        if not (0 <= x < width and 0 <= y < height):
            raise ValueError(f"pixel ({x}, {y}) is outside the {width}x{height} image")

        def side(values, channels):
            if values is None:
                return None
            depth, tid = int(values["depth"][y, x]), int(values["id"][y, x])
            drawn = bool(values["drawn"][y, x]) if "drawn" in values else tid >= 0
            return {
                "value": [int(c) for c in values["value"][y, x, :channels]],
                "drawn": drawn,
                "triangle_id": tid,
                "depth_units": depth,
                "depth": depth / DEPTH_MAX,
            }

        views = []
        for name, p in v.probes.items():
            views.append(
                {
                    "view": name,
                    "channels": p["channels"],
                    "ambiguous": bool(p["ambiguous"][y, x]),
                    "reference": side(p["reference"], p["channels"]),
                    "student": side(p["student"], p["channels"]),
                }
            )
        return {"scene": index, "x": x, "y": y, "views": views}


def _cookie_name(port: int) -> str:
    return f"shaderlab-studio-{port}"  # cookies do not tell ports apart; their names can


def create_app(studio: Studio, token: str, port: int):
    """The Starlette application of `studio`, answering only with `token`, on `port`."""
    require("starlette", "studio")
    from starlette.applications import Starlette
    from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response, StreamingResponse
    from starlette.routing import Mount, Route
    from starlette.staticfiles import StaticFiles

    cookie = _cookie_name(port)
    hosts = {f"127.0.0.1:{port}", f"localhost:{port}"}

    def refused(status: int, text: str):
        return PlainTextResponse(f"{status}: {text}\n", status_code=status)

    class Gate:
        """Every request: this server's Host, and the token (query, header or cookie; a
        POST's in the header)."""

        def __init__(self, app):
            self.app = app

        async def __call__(self, scope, receive, send):
            if scope["type"] != "http":
                return await self.app(scope, receive, send)
            from starlette.requests import Request

            request = Request(scope)
            if request.headers.get("host") not in hosts:
                return await refused(403, "this studio answers on 127.0.0.1 only")(scope, receive, send)
            given = request.headers.get("x-studio-token")
            query = request.query_params.get("token")
            if request.method == "GET":
                given = given or query or request.cookies.get(cookie)
            if not given or not hmac.compare_digest(given.encode(), token.encode()):
                return await refused(403, "this studio needs its token: open the URL `shaderlab lab serve` printed")(
                    scope, receive, send
                )
            if query is None:
                return await self.app(scope, receive, send)

            async def with_cookie(message):
                if message["type"] == "http.response.start":
                    c = SimpleCookie()
                    c[cookie] = token
                    c[cookie].update({"path": "/", "httponly": True, "samesite": "Strict"})
                    headers = list(message.get("headers", []))
                    headers.append((b"set-cookie", c.output(header="").strip().encode()))
                    message = {**message, "headers": headers}
                await send(message)

            return await self.app(scope, receive, with_cookie)

    async def page(request):
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def state(request):
        return JSONResponse(studio.state(), headers={"Cache-Control": "no-store"})

    async def events(request):
        async def stream():
            while True:
                changed = studio._changed
                yield f"data: {json.dumps({'version': studio.version, 'busy': studio.busy})}\n\n"
                try:
                    await asyncio.wait_for(changed.wait(), KEEPALIVE)
                except TimeoutError:
                    yield ": idle\n\n"

        return StreamingResponse(stream(), media_type="text/event-stream", headers={"Cache-Control": "no-store"})

    async def source(request):
        if request.method == "GET":
            try:
                text = studio.path.read_text()
            except (OSError, UnicodeDecodeError) as exc:
                return refused(409, f"{studio.path} cannot be read: {exc}")
            return JSONResponse({"text": text, "file": str(studio.path)}, headers={"Cache-Control": "no-store"})
        body = await request.body()
        if len(body) > MAX_SOURCE + 1024:
            return refused(413, f"a file of at most {MAX_SOURCE} bytes, please")
        try:
            text = json.loads(body)["text"]
            if not isinstance(text, str):
                raise TypeError
        except (ValueError, KeyError, TypeError):
            return refused(400, 'send {"text": "..."} as JSON')
        await asyncio.to_thread(write_text, studio.path, text)
        studio.request_grade()  # at once, not at the next look
        studio._seen = signature(studio.path)
        return JSONResponse({"saved": str(studio.path), "bytes": len(text.encode())})

    def _scene(request) -> int:
        snap = studio.snapshot
        index = int(request.path_params.get("scene", request.query_params.get("scene", "x")))
        if snap is None or not snap.scenes or not 0 <= index < len(snap.scenes):
            raise LookupError
        return index

    async def picture(request):
        try:
            index = _scene(request)
            view = studio.scene_view(index)
            stage = view.cells[int(request.path_params["stage"])]["stage"]
            data = view.pictures[stage][request.path_params["kind"]]
        except (LookupError, ValueError):
            return refused(404, "no such picture")
        return Response(data, media_type="image/png", headers={"Cache-Control": "no-store"})

    async def pixel(request):
        try:
            index = _scene(request)
            x, y = int(request.query_params["x"]), int(request.query_params["y"])
            return JSONResponse(studio.pixel(index, x, y))
        except (LookupError, ValueError) as exc:
            return refused(404, f"no such pixel: {exc}")

    async def orbit(request):
        try:
            body = json.loads(await request.body())
            index = int(body["scene"])
            azimuth, elevation = float(body["azimuth"]), float(body["elevation"])
            if studio.snapshot is None or not 0 <= index < len(studio.snapshot.scenes):
                raise LookupError
        except (ValueError, KeyError, TypeError, LookupError):
            return refused(400, 'send {"scene": index, "azimuth": degrees, "elevation": degrees} as JSON')
        await studio.orbit(index, (azimuth + 180) % 360 - 180, max(-89.0, min(89.0, elevation)))
        return JSONResponse({"version": studio.version, "error": studio.orbit_error})

    @contextlib.asynccontextmanager
    async def lifespan(app):
        await studio.start()
        try:
            yield
        finally:
            await studio.stop()

    app = Starlette(
        routes=[
            Route("/", page),
            Route("/api/state", state),
            Route("/api/events", events),
            Route("/api/source", source, methods=["GET", "POST"]),
            Route("/api/picture/{scene:int}/{stage:int}/{kind:str}.png", picture),
            Route("/api/pixel", pixel),
            Route("/api/orbit", orbit, methods=["POST"]),
            Mount("/static", StaticFiles(directory=STATIC, follow_symlink=False), name="static"),
        ],
        lifespan=lifespan,
    )
    app.add_middleware(Gate)
    return app


def runtime_file(path: Path) -> Path:
    """Where the last server of this file wrote its port and token (mode 0600), so that a
    restarted server answers the page a student left open."""
    import hashlib

    base = Path(os.environ.get("XDG_RUNTIME_DIR") or Path.home() / ".cache") / "shaderlab-studio"
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:16]
    return base / f"{digest}.json"

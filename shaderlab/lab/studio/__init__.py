"""The lab in the browser: `shaderlab lab serve NAME FILE`.

A local web app (Starlette on uvicorn, 127.0.0.1, a random port and a token in the URL it
prints, as Jupyter does) that watches the student's file and has an editor of its own
(CodeMirror, vendored in static/codemirror with its licence). Each save is graded in the
background by `lab check`'s Grader, in a child process with `lab check`'s time limit
(worker.py), and the page shows the score, the stage table, the hints, and per scene the
student's image, the reference and the difference, with a flip toggle, zoom to the pixel,
a pixel inspector (every view's values on both sides) and an orbiting camera whose renders
run on the server, GPU and reference alike (app.py serves it all; static/ is the page).
"""

from __future__ import annotations

import json
import os
import secrets
import socket
import sys
from pathlib import Path

from shaderlab.extras import require


def _bind(port: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("127.0.0.1", port))
    sock.listen(128)  # from now on: a browser opened on the printed URL waits for the app, not refused
    sock.set_inheritable(True)
    return sock


def listen(path: Path, port: int | None = None) -> tuple:
    """(socket, token): on `port` if given; else the port and token this file's last server
    had, when the port is free (a page left open then finds its server again), else a
    random port and a new token."""
    from shaderlab.io.atomic import write_text
    from shaderlab.lab.studio.app import runtime_file

    record = runtime_file(path)
    token = None
    if port is None:
        try:
            last = json.loads(record.read_text())
            port, token = int(last["port"]), str(last["token"])
        except (OSError, ValueError, KeyError, TypeError):
            port = 0
    try:
        sock = _bind(port)
    except OSError:
        if token is None:  # the port asked for explicitly is taken: say so
            raise
        sock, token = _bind(0), None
    token = token or secrets.token_urlsafe(24)
    port = sock.getsockname()[1]
    record.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    write_text(record, json.dumps({"port": port, "token": token, "file": str(path)}) + "\n")
    os.chmod(record, 0o600)
    return sock, token


def serve(
    exercise,
    path,
    port: int | None = None,
    backend: str | None = None,
    seconds: float | None = None,
    memory_mb: int | None = None,
) -> int:
    """Run the studio for `exercise` on the student's file `path` until interrupted."""
    require("starlette", "studio")
    uvicorn = require("uvicorn", "studio")
    from shaderlab.lab.studio.app import Studio, create_app

    path = Path(path).resolve()
    sock, token = listen(path, port)
    port = sock.getsockname()[1]
    studio = Studio(exercise, path, backend, seconds, memory_mb)
    app = create_app(studio, token, port)
    print(
        f"{exercise.title}: the studio of {path}\n"
        f"  http://127.0.0.1:{port}/?token={token}\n"
        f"Open it in your browser; every save of the file (here or in your own editor) is graded. Ctrl-C stops.",
        flush=True,
    )
    config = uvicorn.Config(app, log_level="warning", timeout_graceful_shutdown=1, lifespan="on")
    server = uvicorn.Server(config)
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:
        pass
    finally:
        sock.close()
    print("shaderlab lab serve: stopped", file=sys.stderr)
    return 0

"""The zip a course uploads to Gradescope for one exercise (`shaderlab lab autograder NAME -o DIR`).

Gradescope builds an image from setup.sh (Ubuntu, run as root), then for each submission
copies the student's files into /autograder/submission, runs /autograder/run_autograder and
reads /autograder/results/results.json
(https://gradescope-autograders.readthedocs.io/en/latest/specs/). The zip pins the version
of shaderlab that wrote it, so every submission of a term is graded by the same grader;
run_autograder writes a results.json even where shaderlab itself cannot run.
$SHADERLAB_AUTOGRADER_ROOT (default /autograder) and $SHADERLAB_BIN let a test run it in a
scratch tree laid out the same way.
"""

from __future__ import annotations

import io
import shlex
import zipfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from shaderlab.io.atomic import write_bytes
from shaderlab.lab.model import Exercise, LabError

APT_PACKAGES = "python3 python3-venv python3-pip libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1"
"""Python and Mesa's EGL with llvmpipe: what a headless Ubuntu image needs to grade."""

SETUP = """#!/usr/bin/env bash
# Gradescope runs this once, as root, to build the image that grades {name}.
set -euo pipefail
apt-get update
DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends {apt}
python3 -m venv /opt/shaderlab
/opt/shaderlab/bin/pip install --no-cache-dir {requirement}
/opt/shaderlab/bin/shaderlab doctor
"""

RUN = """#!/usr/bin/env bash
# Gradescope runs this for each submission of exercise {name} (shaderlab {version}).
set -u
root="${{SHADERLAB_AUTOGRADER_ROOT:-/autograder}}"
shaderlab="${{SHADERLAB_BIN:-/opt/shaderlab/bin/shaderlab}}"
results="$root/results/results.json"
mkdir -p "$root/results"
rm -f "$results"
"$shaderlab" lab check {name} "$root/submission" --json "$results" --quiet {options}
status=$?
if [ ! -s "$results" ]; then  # shaderlab did not run at all: say so rather than leave Gradescope without results
  printf '{{"score": 0.0, "output": "The autograder could not run (shaderlab exit status %s): please tell the course staff."}}\\n' \\
    "$status" > "$results"
fi
exit 0
"""


def pinned_version() -> str:
    try:
        return version("shaderlab")
    except PackageNotFoundError:
        raise LabError("shaderlab is not installed as a package, so no version can be pinned: pip install it") from None


def files(exercise: Exercise, hidden_seed: int | None = None, requirement: str | None = None) -> dict:
    """{name in the zip: text}: setup.sh and run_autograder."""
    pinned = pinned_version()
    options = f"--hidden {int(hidden_seed)}" if hidden_seed is not None else ""
    return {
        "setup.sh": SETUP.format(
            name=exercise.name, apt=APT_PACKAGES, requirement=shlex.quote(requirement or f"shaderlab=={pinned}")
        ),
        "run_autograder": RUN.format(name=exercise.name, version=pinned, options=options),
    }


def write_zip(exercise: Exercise, directory, hidden_seed: int | None = None, requirement: str | None = None) -> Path:
    """DIRECTORY/NAME-autograder.zip (written whole or not at all); returns its path."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in files(exercise, hidden_seed, requirement).items():
            info = zipfile.ZipInfo(name)
            info.external_attr = 0o755 << 16  # executable: Gradescope runs both
            z.writestr(info, text)
    path = Path(directory) / f"{exercise.name}-autograder.zip"
    write_bytes(path, buffer.getvalue(), parents=True)
    return path

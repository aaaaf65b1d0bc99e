"""The README's picture of a Python exercise's feedback: the edges solution with a typical
mistake (the top-left rule turned into a bottom-right one), checked as a student checks it,
`shaderlab lab check edges edges.py --html DIR`, and DIR/index.html screenshot with headless
Chromium. Prints the text feedback the page shows and where the PNG went.

    python benchmarks/course_feedback.py [-o docs/course_feedback.png] [--chromium chromium]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOLUTION = ROOT / "tests" / "lab" / "course" / "solutions" / "edges.py"
MISTAKE = ("return dy < 0 or (dy == 0 and dx > 0)", "return dy > 0 or (dy == 0 and dx < 0)")
WINDOW = "1280,920"  # the stage table and the hint are about 130 columns wide


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--output", default=str(ROOT / "docs" / "course_feedback.png"))
    parser.add_argument("--chromium", default="chromium", help="the headless browser that takes the screenshot")
    args = parser.parse_args()
    browser = shutil.which(args.chromium)
    if browser is None:
        raise SystemExit(f"{args.chromium}: not found; install Chromium or name it with --chromium")
    source = SOLUTION.read_text()
    if source.count(MISTAKE[0]) != 1:
        raise SystemExit(f"{SOLUTION}: the edit {MISTAKE[0]!r} no longer applies; update MISTAKE")
    shaderlab = Path(sys.executable).with_name("shaderlab")
    with tempfile.TemporaryDirectory() as tmp:
        mine = Path(tmp) / "edges.py"
        mine.write_text(source.replace(*MISTAKE))
        report = Path(tmp) / "report"
        check = subprocess.run(
            [str(shaderlab), "lab", "check", "edges", "edges.py", "--html", "report"],
            cwd=tmp,
            capture_output=True,
            text=True,
        )
        if check.returncode != 1:  # the mistake must lose points, and nothing else go wrong
            raise SystemExit(f"lab check exited {check.returncode}:\n{check.stdout}{check.stderr}")
        print(check.stdout)
        shot = Path(tmp) / "shot.png"  # Chromium writes in place: copy a whole file over the old one
        subprocess.run(
            [
                browser,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--hide-scrollbars",
                f"--screenshot={shot}",
                f"--window-size={WINDOW}",
                (report / "index.html").as_uri(),
            ],
            check=True,
            capture_output=True,
        )
        from shaderlab.io.atomic import write_bytes

        write_bytes(args.output, shot.read_bytes())
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

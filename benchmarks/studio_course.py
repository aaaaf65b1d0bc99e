"""What the course's picture costs a Python exercise's studio re-grade: the median seconds of
lab.course.grade on the solution without and with picture=True (the studio's CourseWorker
asks for it; a second contained child runs the picture's calls, and the GPU draws its twin
where one exists), and of encoding the page's pictures (studio.worker.picture_view).

    python benchmarks/studio_course.py [NAMES...] [--repeat N]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import median_seconds  # noqa: E402

SOLUTIONS = Path(__file__).resolve().parents[1] / "tests" / "lab" / "course" / "solutions"


def main() -> None:
    from shaderlab.lab.course import COURSE, grade
    from shaderlab.lab.course.pictures import PICTURES
    from shaderlab.lab.studio.worker import picture_view

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="course exercises with a picture (default: all of them)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per median (default 3)")
    args = parser.parse_args()
    names = args.names or sorted(PICTURES)
    print(f"{'exercise':<12} {'table (s)':>10} {'+ picture (s)':>14} {'encode (s)':>11}")
    for name in names:
        ex, path = COURSE[name], SOLUTIONS / f"{name}.py"
        table = median_seconds(lambda: grade(ex, path), args.repeat)
        drawn = grade(ex, path, picture=True)
        both = median_seconds(lambda: grade(ex, path, picture=True), args.repeat)
        encode = median_seconds(lambda: picture_view(drawn.picture), args.repeat)
        print(f"{name:<12} {table:>10.2f} {both:>14.2f} {encode:>11.3f}")


if __name__ == "__main__":
    main()

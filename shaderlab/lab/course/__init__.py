"""The course's Python exercises: the rasterizer, clipping, the z-buffer, shading,
textures, shadows and the geometry algorithms, written by the student in Python and graded
function by function against the reference twin.

    from shaderlab.lab.course import COURSE, grade
    result = grade(COURSE["lines"], "lines.py")      # runs lines.py in a contained child process
    print(result.text())                             # the stage table, the score, the hints

model.py holds the records and the shared judges; rasterization.py, clipping.py,
shading.py and geometry.py the exercises (cases, expectations from the reference,
typical mistakes); sandbox.py and child.py run a submission; grader.py judges and
reports. exercises/NAME/ holds each starter and its README; the solutions are in tests/.
"""

from shaderlab.lab.course import clipping, geometry, rasterization, shading  # noqa: F401  (registers them)
from shaderlab.lab.course.grader import CourseResult, grade, write_results
from shaderlab.lab.course.model import COURSE, Exercise, Function, Mistake

__all__ = ["COURSE", "CourseResult", "Exercise", "Function", "Mistake", "grade", "write_results"]

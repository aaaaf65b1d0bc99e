"""The shader lab: exercises with starter GLSL, graded stage by stage against the reference.

    from shaderlab.lab import EXERCISES, Grader
    with Grader(EXERCISES["phong"]) as grader:          # one GL context; reference results kept
        result = grader.grade("phong.glsl")            # score, stages per scene, hints
    print(feedback.text_report(result))

model.py holds the records (Exercise, LabScene, View, Stage, Mistake; the EXERCISES
registry), exercises/ one module per exercise, grading.py the comparison and the
diagnosis, feedback.py the text, pictures, HTML and Gradescope's results.json, scenes.py
the hidden scenes, submission.py reading a submission as untrusted data, sandbox.py grading
in a spawned child under time and memory limits, staff.py the self-test against a folder of
solutions and grading a folder of submissions, mutants.py the graders' mutation test,
autograder.py the Gradescope zip; shaderlab/cli/lab.py has the `shaderlab lab` commands. The starters and their instructions are
in shaders/lab/NAME/.
"""

from shaderlab.lab import exercises  # noqa: F401  (registers the exercises)
from shaderlab.lab.grading import DriverProblem, Grader, LabError, LabRenderer, Result
from shaderlab.lab.model import EXERCISES, Exercise, LabScene, Mistake, Stage, View

__all__ = [
    "EXERCISES",
    "Exercise",
    "LabScene",
    "Mistake",
    "Stage",
    "View",
    "Grader",
    "LabRenderer",
    "Result",
    "LabError",
    "DriverProblem",
]

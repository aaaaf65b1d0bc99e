"""The shader lab: exercises with starter GLSL, graded stage by stage against the reference."""

from .model import EXERCISES, Exercise, LabScene, Mistake, Stage, View
from . import exercises  # noqa: F401  (registers the exercises)
from .grading import DriverProblem, Grader, LabError, LabRenderer, Result

__all__ = ["EXERCISES", "Exercise", "LabScene", "Mistake", "Stage", "View", "Grader", "LabRenderer", "Result",
           "LabError", "DriverProblem"]

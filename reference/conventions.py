"""Moved to shaderlab.conventions (the model both twins share); this name keeps old imports working:
shaderlab.reference.conventions is that very module."""

import sys

from shaderlab import conventions

sys.modules[__name__] = conventions

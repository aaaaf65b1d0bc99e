"""Moved to shaderlab.scene (the model both twins share); this name keeps old imports working:
shaderlab.reference.scene is that very module."""

import sys

from shaderlab import scene

sys.modules[__name__] = scene

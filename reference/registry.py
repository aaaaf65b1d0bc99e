"""Moved to shaderlab.registry (the model both twins share); this name keeps old imports working:
shaderlab.reference.registry is that very module."""

import sys

from shaderlab import registry

sys.modules[__name__] = registry

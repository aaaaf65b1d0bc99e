"""Moved to shaderlab.transforms (the model both twins share); this name keeps old imports working:
shaderlab.reference.transforms is that very module."""

import sys

from shaderlab import transforms

sys.modules[__name__] = transforms

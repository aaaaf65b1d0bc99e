"""Sample assets shipped with shaderlab (provenance in README.md beside this file)."""

from pathlib import Path

DATA_DIR = Path(__file__).parent  # installed as files, never zipped
BUNNY = DATA_DIR / "bunny.obj"
"""The Stanford bunny, low resolution: 1,839 vertices, 3,674 triangles, closed."""
BRICK = DATA_DIR / "brick.png"
"""A 512×512 greyscale brick texture (CC0)."""
TEAPOT = DATA_DIR / "teapot.txt"
"""The Utah teapot's 32 bicubic Bézier patches (Newell's layout; curves.teapot_patches reads it)."""

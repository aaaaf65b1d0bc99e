"""GLSL programs, one per file, and shared functions in include/ (found with importlib.resources)."""

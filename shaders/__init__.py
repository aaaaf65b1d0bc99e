"""GLSL programs, one per file, and shared functions in include/ (found beside this file: gl.programs.SHADER_DIR)."""

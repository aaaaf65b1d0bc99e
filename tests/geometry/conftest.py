"""Shared fixtures for the geometry tests (meshes built in geometry_meshes; the bunny ships with the package as reference.data.BUNNY)."""

import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # `import geometry_meshes` in any import mode
    sys.path.insert(0, str(HERE))

from geometry_meshes import half_bunny, icosahedron  # noqa: E402

from shaderlab.data import BUNNY  # noqa: E402


@pytest.fixture(scope="session")
def bunny():
    from shaderlab.io.meshio import read_mesh

    data = read_mesh(BUNNY)
    v, f = data.positions.astype(np.float64), data.faces.astype(np.int64)
    assert v.shape == (1839, 3) and f.shape == (3674, 3)
    return v, f


@pytest.fixture(scope="session")
def ico():
    return icosahedron()


@pytest.fixture(scope="session")
def bunny_half(bunny):
    return half_bunny(*bunny)

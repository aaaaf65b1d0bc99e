"""Shared fixtures for the geometry tests (meshes built in geometry_meshes; the bunny ships with the package as reference.data.BUNNY)."""

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
for path in (ROOT, HERE):  # `import reference` and `import geometry_meshes` in any import mode
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

from geometry_meshes import half_bunny, icosahedron, read_obj  # noqa: E402

from reference.data import BUNNY  # noqa: E402


@pytest.fixture(scope="session")
def bunny():
    v, f = read_obj(BUNNY)
    assert v.shape == (1839, 3) and f.shape == (3674, 3)
    return v, f


@pytest.fixture(scope="session")
def ico():
    return icosahedron()


@pytest.fixture(scope="session")
def bunny_half(bunny):
    return half_bunny(*bunny)

"""Shared fixtures of the core tests: seeded rotations, the hard cases, scipy references.

The helper functions themselves live in ``core_helpers.py`` (importable from
every test module); the fixtures here hand out seeded data built from them.
"""

from __future__ import annotations

import numpy as np
import pytest

from core_helpers import hard_quaternions, random_quaternions

#: Random rotations per accuracy test (the issue asks for at least 10,000).
RANDOM_COUNT = 10_000


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)


@pytest.fixture(scope="session")
def random_q() -> np.ndarray:
    """10,000 seeded uniform unit quaternions (w, x, y, z), not canonical."""
    return random_quaternions(np.random.default_rng(20240601), RANDOM_COUNT)


@pytest.fixture(scope="session")
def hard_q() -> np.ndarray:
    """The hard cases of ``core_helpers.hard_quaternions``."""
    return hard_quaternions(np.random.default_rng(7))


@pytest.fixture(scope="session")
def all_q(random_q, hard_q) -> np.ndarray:
    """Random rotations followed by the hard cases."""
    return np.concatenate([random_q, hard_q])

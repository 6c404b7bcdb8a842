"""core.random: uniform on SO(3) and on the circle (Kolmogorov-Smirnov), reproducible by seed, in any process.

The distribution tests run at a fixed seed, so they are deterministic; each has a companion showing that a
biased generator fails the same test at the same sample size, so that the test can fail.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import core

ROOT = Path(__file__).resolve().parents[2]
#: Samples per distribution test, and the seed they are drawn with.
SAMPLES = 100_000
SEED = 0
#: A uniform generator passes at this level; the biased ones below fall under 1e-10 (1e-15 and less).
P_MIN = 0.01


def angle_cdf(t: np.ndarray) -> np.ndarray:
    """CDF of the rotation angle of a uniform rotation: the density (1 - cos t) / pi on [0, pi] integrates to this."""
    return (t - np.sin(t)) / np.pi


UNIFORM_COMPONENT = stats.uniform(-1, 2).cdf  # a uniform unit vector's components are uniform on [-1, 1] (Archimedes)
UNIFORM_ANGLE = stats.uniform(-np.pi, 2 * np.pi).cdf


def p_values_3d(q: np.ndarray) -> dict[str, float]:
    """KS p-values of unit quaternions (N, 4): their angles against (t - sin t) / pi, each axis component against
    uniform on [-1, 1]."""
    axis, angle = core.axis_angle_from_quaternion(q)
    p = {"angle": stats.kstest(angle, angle_cdf).pvalue}
    p.update({f"axis {'xyz'[k]}": stats.kstest(axis[:, k], UNIFORM_COMPONENT).pvalue for k in range(3)})
    return p


def test_3d_rotations_are_uniform_on_so3():
    p = p_values_3d(core.random(SAMPLES, 3, seed=SEED))
    assert min(p.values()) > P_MIN, p


def test_2d_angles_are_uniform_on_the_circle():
    angles = core.angle_from_complex(core.random(SAMPLES, 2, seed=SEED))
    assert np.all((angles > -np.pi) & (angles <= np.pi))
    assert stats.kstest(angles, UNIFORM_ANGLE).pvalue > P_MIN


def _uniform_euler_angles(rng: np.random.Generator) -> np.ndarray:
    """The classic mistake: each ZYX angle uniform over its range. Too few rotations near the identity."""
    angles = np.c_[
        rng.uniform(-np.pi, np.pi, SAMPLES),
        rng.uniform(-np.pi / 2, np.pi / 2, SAMPLES),
        rng.uniform(-np.pi, np.pi, SAMPLES),
    ]
    return core.quaternion_from_euler(angles, "ZYX", "intrinsic")


def _normalised_cube(rng: np.random.Generator) -> np.ndarray:
    """Uniform in the cube [-1, 1]^4, normalised: too many rotations towards the cube's corners."""
    q = rng.uniform(-1, 1, (SAMPLES, 4))
    unit: np.ndarray = q / np.linalg.norm(q, axis=1, keepdims=True)
    return unit


def _uniform_angle_and_axis(rng: np.random.Generator) -> np.ndarray:
    """A uniform axis, but the angle uniform on [0, pi] rather than of density (1 - cos t) / pi."""
    axis = rng.standard_normal((SAMPLES, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return core.quaternion_from_axis_angle(axis, rng.uniform(0, np.pi, SAMPLES))


@pytest.mark.parametrize("biased", [_uniform_euler_angles, _normalised_cube, _uniform_angle_and_axis])
def test_a_biased_3d_generator_fails_the_same_test(biased: Callable[[np.random.Generator], np.ndarray]):
    p = p_values_3d(biased(np.random.default_rng(SEED)))
    assert p["angle"] < 1e-10, p


def test_a_biased_2d_generator_fails_the_same_test():
    # the angle of a point uniform in the square: too many near the diagonals
    xy = np.random.default_rng(SEED).uniform(-1, 1, (SAMPLES, 2))
    assert stats.kstest(np.arctan2(xy[:, 1], xy[:, 0]), UNIFORM_ANGLE).pvalue < 1e-10


# Reproducibility


def test_numpys_stream_is_the_one_the_seeds_were_given_for():
    """The first draws for seed 0. This fails if numpy changes the stream of PCG64's `standard_normal` or
    `uniform` (NEP 19 lets a new version do so): every seed a client kept would then give other rotations,
    which the release notes must say."""
    expected_3d = [
        [0.1865168763949313, -0.19597346002732666, 0.950047103190218, 0.15561606441711276],
        [-0.3084949330512849, 0.20824457742971741, 0.7509807854934109, 0.5454291265347876],
    ]
    np.testing.assert_allclose(core.random(2, 3, seed=0), expected_3d, rtol=1e-15)
    expected_2d = [[0.652016263584366, 0.7582049802141123], [0.12400357169577365, -0.9922817715783613]]
    np.testing.assert_allclose(core.random(2, 2, seed=0), expected_2d, rtol=1e-15)


@pytest.mark.parametrize("dimension", [2, 3])
def test_a_seed_gives_the_same_rotations_in_another_process(dimension: int):
    code = f"import sys, core; sys.stdout.buffer.write(core.random(5000, {dimension}, seed=12345).tobytes())"
    other = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, check=True, timeout=120).stdout
    assert other == core.random(5000, dimension, seed=12345).tobytes()


def test_seeds_differ_and_none_draws_fresh_entropy():
    for dimension in (2, 3):
        assert not np.array_equal(core.random(10, dimension, seed=1), core.random(10, dimension, seed=2))
        assert not np.array_equal(core.random(10, dimension), core.random(10, dimension))
    # the largest seed works, and is not the smallest
    assert not np.array_equal(core.random(3, 3, seed=core.MAX_SEED), core.random(3, 3, seed=0))


@pytest.mark.parametrize("seed", [-1, core.MAX_SEED + 1, 1.5, True, "1"])
def test_a_seed_outside_the_range_is_refused(seed: object):
    with pytest.raises(core.RotationError, match=r"^Expected a seed from 0 to 9223372036854775807 \(MAX_SEED\), got"):
        core.random(3, 3, seed=seed)


@pytest.mark.parametrize("count", [0, -1, 2.0, True])
def test_a_count_that_is_not_a_positive_integer_is_refused(count: object):
    with pytest.raises(core.ShapeError, match="^Expected a count of at least 1, got"):
        core.random(count, 3)

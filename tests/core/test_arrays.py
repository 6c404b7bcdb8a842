"""Array plumbing: row norms in both modes, over one axis or two."""

from __future__ import annotations

import numpy as np
import pytest

from core._arrays import row_norms, sum_squares


@pytest.mark.parametrize("shape", [(5, 4), (5000, 3), (5, 3, 3), (5000, 2, 2)])
def test_row_norms_are_the_euclidean_norms_over_every_other_axis(shape, rng):
    rows = rng.standard_normal(shape)
    expected = np.linalg.norm(rows.reshape(shape[0], -1), axis=1)
    for rescale in (True, False):
        np.testing.assert_allclose(row_norms(rows, rescale=rescale), expected, rtol=1e-15)


def test_only_the_rescaled_norms_survive_extreme_rows():
    rows = np.array([[3.0, 4.0, 0.0], [3e200, 4e200, 0.0], [3e-200, 4e-200, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(row_norms(rows), [5.0, 5e200, 5e-200, 0.0], rtol=1e-15)
    with np.errstate(over="ignore", under="ignore"):
        np.testing.assert_array_equal(row_norms(rows, rescale=False), [5.0, np.inf, 0.0, 0.0])


@pytest.mark.parametrize("rows", [1, 2, 63, 64, 1000])
@pytest.mark.parametrize("width", [2, 3, 4])
def test_sum_squares_adds_in_index_order_at_every_size(rows: int, width: int) -> None:
    # The order the C kernels and the one-rotation path add in, whichever path a batch of this size takes;
    # einsum and BLAS add three or four squares otherwise, an ulp apart in a quarter to a third of rows.
    values = np.random.default_rng(rows * width).normal(size=(rows, width)) * np.array([1.0, 1e-3, 7.0, 0.3])[:width]
    expected = values[:, 0] * values[:, 0]
    for k in range(1, width):
        expected = expected + values[:, k] * values[:, k]
    np.testing.assert_array_equal(sum_squares(values), expected)
    np.testing.assert_array_equal(row_norms(values, rescale=False), np.sqrt(expected))

"""The C segment search of the interpolators (rs_locate) against its numpy reference, bit for bit.

``_locate`` gives each sample time its segment (numpy's ``searchsorted(times, t, "right") - 1``, clipped to the
last segment) and its fraction of that segment. The kernel does a binary search a sample and the same two IEEE
operations for the fraction, so index and fraction are equal to the last bit, keyframe times and the floats
beside them included, whether a run of samples takes the segment of the run before (ordered samples) or is
searched for. The interpolators that evaluate in one pass (the search fused into slerp's and nlerp's kernels) take
every sample at once; they must give what the chunked evaluation gives.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import core
from core import _native
from core.interpolate import _base
from core.interpolate._base import _locate_reference


def _check(times: np.ndarray, t: np.ndarray) -> None:
    index, fraction = _native.locate(times, t)
    expected_index, expected_fraction = _locate_reference(times, t)
    if times.shape[0] == 2:
        assert index is None and expected_index is None
    else:
        assert index is not None and expected_index is not None
        np.testing.assert_array_equal(index, expected_index)
    np.testing.assert_array_equal(fraction, expected_fraction)
    assert np.all((fraction >= 0) & (fraction <= 1))


@pytest.mark.parametrize("k", [2, 3, 4, 7, 64, 1000])
def test_every_keyframe_time_and_its_neighbours_land_where_numpy_puts_them(k: int) -> None:
    rng = np.random.default_rng(k)
    times = np.concatenate([[-2.5], np.sort(rng.uniform(-2.5, 4.0, k - 2)), [4.0]])
    times = np.unique(times)
    edges = np.concatenate([times, np.nextafter(times, np.inf), np.nextafter(times, -np.inf)])
    t = np.clip(np.concatenate([edges, rng.uniform(times[0], times[-1], 20_000)]), times[0], times[-1])
    _check(times, t)


@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(np.float64, st.integers(2, 40), elements=st.floats(-1e6, 1e6), unique=True),
    st.lists(st.floats(0, 1), min_size=1, max_size=50),
)
def test_random_keyframes_and_samples(raw: np.ndarray, positions: list[float]) -> None:
    times = np.sort(raw)
    t = np.clip(times[0] + np.array(positions) * (times[-1] - times[0]), times[0], times[-1])
    _check(times, np.concatenate([t, times]))


@pytest.mark.parametrize("k", [3, 4, 7, 64])
@pytest.mark.parametrize("order", ["ascending", "descending", "repeated"])
def test_ordered_samples_through_every_keyframe_time_land_where_numpy_puts_them(k: int, order: str) -> None:
    # Eight samples in the segment of the eight before take that segment without a search: dense ordered samples
    # cross each keyframe time (and its neighbours) inside such a run, where the segment must change exactly there.
    times = np.unique(np.concatenate([[0.0], np.random.default_rng(k).uniform(0.0, 5.0, k - 2), [5.0]]))
    edges = np.concatenate([times, np.nextafter(times, np.inf), np.nextafter(times, -np.inf)])
    t = np.sort(np.clip(np.concatenate([edges, np.linspace(0.0, 5.0, 4_001)]), 0.0, 5.0))
    if order == "descending":
        t = t[::-1].copy()
    elif order == "repeated":
        t = np.repeat(t, 9)
    _check(times, t)
    for n in range(1, 18):  # every length of a last, partial group of eight
        _check(times, t[:n])
        _check(times, t[-n:])


def test_a_large_batch_cut_across_threads_is_the_same() -> None:
    times = np.linspace(0.0, 3.0, 31) ** 2
    t = np.random.default_rng(5).uniform(0.0, 9.0, 3 * _native.MIN_ROWS_PER_THREAD + 17)
    _check(times, t)


@pytest.mark.parametrize("method", ["nlerp", "nlerp_blow", "slerp"])
@pytest.mark.parametrize("dimension", [2, 3])
def test_one_pass_interpolators_take_every_sample_at_once_and_match_the_chunked_path(
    method: str, dimension: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    times = np.array([0.0, 0.5, 2.0, 2.25, 4.0])
    interpolator = core.make_interpolator(method, times, core.random(5, dimension, 11), dimension=dimension)
    t = np.random.default_rng(2).uniform(0.0, 4.0, 3 * _base._CHUNK + 5)
    calls: list[int] = []
    evaluate = type(interpolator)._evaluate
    monkeypatch.setattr(type(interpolator), "_evaluate", lambda self, s: calls.append(s.shape[0]) or evaluate(self, s))
    whole = interpolator(t)
    assert calls == [t.shape[0]]
    monkeypatch.setattr(type(interpolator), "_one_pass", False)
    chunked = interpolator(t)
    assert calls[1:] == [_base._CHUNK] * 3 + [5]
    np.testing.assert_array_equal(whole, chunked)

from __future__ import annotations

import numpy as np
import pytest

from aispo.grasp.stats import clustered_paired_p, mcnemar_exact, p_text, wilson_interval


def test_wilson_known_values():
    low, high = wilson_interval(0, 100)
    assert low == 0.0 and high == pytest.approx(0.0370, abs=1e-4)
    low, high = wilson_interval(50, 100)
    assert (low, high) == pytest.approx((0.4038, 0.5962), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(5, 3)


def test_mcnemar_exact():
    assert mcnemar_exact(0, 5) == pytest.approx(0.0625)
    assert mcnemar_exact(3, 3) == 1.0 and mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(1, 9) == pytest.approx(2 * 11 / 1024)


def test_p_values_print_without_underflowing_to_zero():
    assert mcnemar_exact(1097, 35) == 0.0  # the grasp table's gt row against aispo: below the smallest double
    assert p_text(mcnemar_exact(1097, 35)) == "< 1e-300"
    assert p_text(mcnemar_exact(0, 5)) == "0.0625" and p_text(7.41e-09) == "7.41e-09"



def test_clustered_paired_p_counts_an_object_once_however_many_trials_it_has():
    # Five objects, each lost on all three of its trials: McNemar sees 15 independent losses, the clustered test
    # five clusters, whose 2**5 equally likely swaps give the observed total or its mirror in 2 of 32.
    assert mcnemar_exact(0, 15) == pytest.approx(2 / 2**15)
    assert clustered_paired_p([0] * 5, [3] * 5) == pytest.approx(2 / 32)
    assert clustered_paired_p([3] * 5, [0] * 5) == pytest.approx(2 / 32)  # two-sided
    assert clustered_paired_p([1, 0], [0, 1]) == 1.0 and clustered_paired_p([2, 1], [2, 1]) == 1.0


def test_clustered_paired_p_random_swaps_are_reproducible_and_close_to_exact():
    rng = np.random.default_rng(3)
    a, b = rng.integers(0, 4, 40), rng.integers(0, 4, 40)
    b[:12] = np.minimum(b[:12] + 2, 3)  # the reference ahead on some objects
    p = clustered_paired_p(a, b, n_resamples=4000, seed=1)
    assert p == clustered_paired_p(a, b, n_resamples=4000, seed=1)
    assert abs(p - clustered_paired_p(a, b, n_resamples=40_000, seed=2)) < 0.02
    assert 0 < p < 1


def test_clustered_paired_p_refuses_unpaired_counts():
    with pytest.raises(ValueError, match="one count per cluster"):
        clustered_paired_p([1, 2, 3], [1, 2])

"""Interval and paired-test statistics for success rates, from scipy."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.stats import binomtest, permutation_test


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (0, 1) when n = 0."""
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0
    interval = binomtest(successes, n).proportion_ci(confidence_level=confidence, method="wilson")
    return max(0.0, float(interval.low)), min(1.0, float(interval.high))


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value from the discordant pairs (a succeeded only / b succeeded only): the
    binomial test of the discordant pairs against one half."""
    if only_a < 0 or only_b < 0:
        raise ValueError(f"discordant counts must be >= 0, got {only_a}, {only_b}")
    if only_a + only_b == 0:
        return 1.0
    return float(binomtest(only_a, only_a + only_b, 0.5).pvalue)


def clustered_paired_p(method: Sequence[int], reference: Sequence[int], n_resamples: int = 20_000,
                       seed: int = 0) -> float:
    """Two-sided paired randomisation test of two methods' successes summed per cluster of correlated trials.

    The trials of one object share its depth map and so mostly its grasp: they succeed or fail together, and
    McNemar's test, which counts each trial as independent, overstates the evidence. Under the null hypothesis
    the two methods' counts may be swapped within each cluster; the statistic is the difference of the totals.
    Exact when 2 ** clusters <= n_resamples, else `n_resamples` random swaps from `seed` (reproducible)."""
    method, reference = np.asarray(method, dtype=float), np.asarray(reference, dtype=float)
    if method.shape != reference.shape or method.ndim != 1:
        raise ValueError(f"need one count per cluster for both methods, got shapes {method.shape} and "
                         f"{reference.shape}")
    if not (method != reference).any():
        return 1.0

    def total_difference(a, b, axis=-1):
        return np.sum(a, axis=axis) - np.sum(b, axis=axis)

    result = permutation_test((method, reference), total_difference, permutation_type="samples", vectorized=True,
                              n_resamples=n_resamples, random_state=seed)
    return float(min(1.0, result.pvalue))


def p_text(p: float) -> str:
    """A p-value for a table: 3 significant digits, and "< 1e-300" where it underflows to 0 in floating point."""
    return "< 1e-300" if p == 0 else f"{p:.3g}"

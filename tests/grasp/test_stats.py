from __future__ import annotations

import pytest

from aispo.grasp.stats import mcnemar_exact, p_text, wilson_interval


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

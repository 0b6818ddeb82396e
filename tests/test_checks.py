"""effcomm.checks: what each check accepts, and its message (callers' tests match them)."""

import math

import numpy as np
import pytest
import torch

from effcomm.checks import (
    check_finite,
    check_int,
    check_positive,
    check_probability,
    check_python_int,
    check_real,
    check_seed,
    check_snr_db,
)


def test_integer_checks():
    assert check_int("L", np.int64(4), 2) == 4 and type(check_int("L", np.int64(4), 2)) is int
    for bad in (True, 1.0, 1):
        with pytest.raises(ValueError, match=r"^L must be an integer >= 2, got "):
            check_int("L", bad, 2)
    with pytest.raises(ValueError, match=r"^B must be an integer \[1, 16\], got 17$"):
        check_int("B", 17, 1, 16)
    assert check_python_int("seed", 0, 0) == 0
    for bad in (True, np.int64(3), 3.0, -1):
        with pytest.raises(ValueError, match=r"^seed must be an int >= 0, got "):
            check_python_int("seed", bad, 0)


def test_real_checks():
    with pytest.raises(ValueError, match=r"^p must be a number in \[0.0, 1.0\], got '0.5'$"):
        check_probability("p", "0.5")  # strings are not numbers (issue 24)
    with pytest.raises(ValueError, match=r"^delta must be in \[0, 1\], got 2$"):
        check_probability("delta", 2, 0, 1)
    with pytest.raises(ValueError, match=r"^p must be a number in \[0.0, 1.0\]"):
        check_probability("p", "x")
    assert check_snr_db(math.inf) == math.inf
    with pytest.raises(ValueError, match="snr_db must be a real number of dB"):
        check_snr_db(-math.inf)
    with pytest.raises(ValueError, match=r"^snr_db must be a finite number, got inf$"):
        check_finite("snr_db", math.inf)
    check_positive("std", 0.0, allow_zero=True)
    with pytest.raises(ValueError, match=r"^lr must be a finite number > 0, got 0$"):
        check_positive("lr", 0)


def test_seed_check_one_range_for_every_command():
    assert check_seed("--seed", 0) == 0 and check_seed("--seed", 2**31 - 1) == 2**31 - 1
    for bad in (-1, 2**31, 10**20, True, 1.0):
        with pytest.raises(ValueError, match=r"^--seed must be an integer \[0, 2147483647\], got"):
            check_seed("--seed", bad)
    assert check_seed("--seed", 2**31 - 3, count=3) == 2**31 - 3  # seeds up to 2**31 - 1
    with pytest.raises(
        ValueError, match=r"^--seed must be an integer \[0, 2147483645\] \(with 3 seeds\), got"
    ):
        check_seed("--seed", 2**31 - 2, count=3)


def test_one_rule_for_real_numbers():
    for ok in (1, 0.5, np.float32(0.5), np.int64(2), np.array(0.5), torch.tensor(0.5)):
        assert type(check_real("x", ok)) is float and check_real("x", ok) == float(ok)
        assert check_probability("p", ok, 0, 2) == float(ok)
        check_positive("x", ok)
    for bad in ("0.5", True, np.bool_(True), None, 1j, torch.tensor([0.5]), torch.tensor(True)):
        with pytest.raises(ValueError, match=r"^x must be a real number, got "):
            check_real("x", bad)
        with pytest.raises(ValueError, match=r"^x must be a finite number"):
            check_finite("x", bad)
        with pytest.raises(ValueError, match=r"^x must be a finite number > 0"):
            check_positive("x", bad)
        with pytest.raises(ValueError, match=r"^snr_db must be a real number of dB"):
            check_snr_db(bad)

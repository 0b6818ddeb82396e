"""Argument validation shared by the whole package.

Each check returns the value it accepts (converted where it says so) or raises ``ValueError``
naming the argument and its range; tests and users match these messages, so each wording stays
as it is. The two integer checks differ on purpose: :func:`check_int` takes anything that is an
integer (``operator.index``: NumPy integers too), :func:`check_python_int` only a Python ``int``.
Neither takes a ``bool``.
"""

from __future__ import annotations

import math
import operator

__all__ = [
    "check_finite",
    "check_int",
    "check_learning_config",
    "check_positive",
    "check_probability",
    "check_python_int",
    "check_seed",
    "check_snr_db",
]

#: the largest seed any command accepts: seeds feed ``torch.manual_seed`` and NumPy/int32 envs.
SEED_MAX = 2**31 - 1


def check_int(name: str, value: object, low: int, high: int | None = None) -> int:
    """Return ``value`` as an int, or raise ``ValueError`` naming ``name`` and its range."""
    rng = f"[{low}, {high}]" if high is not None else f">= {low}"
    try:
        if isinstance(value, bool):
            raise TypeError
        v = operator.index(value)  # int and NumPy integers, not floats
    except TypeError:
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}") from None
    if v < low or (high is not None and v > high):
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}")
    return v


def check_seed(name: str, value: object, count: int = 1) -> int:
    """Return ``value`` if it is a seed in ``[0, SEED_MAX - (count - 1)]`` (so that the ``count``
    seeds ``value .. value + count - 1`` all fit), else raise ``ValueError`` naming ``name`` and
    that range: one seed range for every command, defined here."""
    high = SEED_MAX - (count - 1)
    try:
        return check_int(name, value, 0, high)
    except ValueError:
        if count > 1:
            raise ValueError(
                f"{name} must be an integer [0, {high}] (with {count} seeds), got {value!r}"
            ) from None
        raise


def check_python_int(name: str, value: object, low: int) -> int:
    """Return ``value`` if it is a Python ``int`` (not a ``bool``) >= ``low``, else raise
    ``ValueError``: ``"{name} must be an int >= {low}, got {value!r}"``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} must be an int >= {low}, got {value!r}")
    return value


def check_positive(name: str, value: float, allow_zero: bool = False) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``value`` is a finite number > 0 (or >= 0)."""
    ok = isinstance(value, int | float) and math.isfinite(value)
    ok = ok and (value >= 0 if allow_zero else value > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {bound}, got {value!r}")


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` unless it is finite."""
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return v


def check_probability(name: str, value: float, low: float = 0.0, high: float = 1.0) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and ``[low, high]``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in [{low}, {high}], got {value!r}") from None
    if math.isnan(v) or not low <= v <= high:
        raise ValueError(f"{name} must be in [{low}, {high}], got {value!r}")
    return v


def check_snr_db(value: float, name: str = "snr_db") -> float:
    """Validate an SNR in dB: a real number or +inf (noiseless); NaN and -inf are errors."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a real number of dB in (-inf, +inf], got {value!r}"
        ) from None
    if math.isnan(v) or v == -math.inf:
        raise ValueError(f"{name} must be a real number of dB in (-inf, +inf], got {value!r}")
    return v


def check_learning_config(cfg: object) -> None:
    """The checks every off-policy learner config shares (DQN, DDPG, the comm learners):
    ``gamma`` and ``tau`` in [0, 1], ``batch_size`` and ``replay_capacity`` >= 1 (ValueError
    naming the field and its range)."""
    for name in ("gamma", "tau"):
        check_probability(name, getattr(cfg, name), 0, 1)
    for name in ("batch_size", "replay_capacity"):
        v = getattr(cfg, name)
        if int(v) < 1:
            raise ValueError(f"{name} must be >= 1, got {v!r}")

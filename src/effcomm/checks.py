"""Argument validation shared by the whole package.

Each check returns the value it accepts (converted where it says so) or raises ``ValueError``
naming the argument and its range; tests and users match these messages, so each wording stays
as it is. The two integer checks differ on purpose: :func:`check_int` takes anything that is an
integer (``operator.index``: NumPy integers too), :func:`check_python_int` only a Python ``int``.
Neither takes a ``bool``.

One rule for real-valued arguments (:func:`check_real`, and through it :func:`check_finite`,
:func:`check_positive`, :func:`check_probability`, :func:`check_snr_db`): a real number is a
Python ``int`` or ``float``, a NumPy integer or floating scalar (or 0-d array), or a 0-d real
tensor; strings, ``bool`` (Python or NumPy), complex numbers and ``None`` are not.

Tensor arguments (:func:`as_tensor`, :func:`check_last_dim`, :func:`check_values_in`,
:func:`check_all_finite`): the value checks (ranges, NaN) read every entry and, on an
accelerator, would cost a host synchronisation per call; like the environments' move checks
they run on CPU tensors only (:func:`checks_values`). Shape and dtype checks run everywhere.
"""

from __future__ import annotations

import math
import numbers
import operator

import numpy as np
import torch
from torch import Tensor

__all__ = [
    "as_tensor",
    "check_all_finite",
    "check_finite",
    "check_hidden",
    "check_int",
    "check_last_dim",
    "check_learning_config",
    "check_positive",
    "check_probability",
    "check_python_int",
    "check_real",
    "check_seed",
    "check_snr_db",
    "check_values_in",
    "checks_values",
]

#: the largest seed any command accepts: seeds feed ``torch.manual_seed`` and NumPy/int32 envs.
SEED_MAX = 2**31 - 1


def _as_real(value: object) -> float | None:
    """``float(value)`` if ``value`` is a real number by the module's rule, else None."""
    if isinstance(value, bool | np.bool_):
        return None
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        return float(value)
    if (
        isinstance(value, Tensor)
        and value.ndim == 0
        and value.dtype != torch.bool
        and not value.dtype.is_complex
    ):
        return float(value)
    return None


def check_real(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` unless it is a real number (see the
    module docstring: not a string or a bool)."""
    v = _as_real(value)
    if v is None:
        raise ValueError(f"{name} must be a real number, got {value!r}")
    return v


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


def check_hidden(name: str, hidden: object) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``hidden`` is a non-empty tuple of Python
    ints >= 1 (a network's hidden widths)."""
    if (
        not isinstance(hidden, tuple)
        or not hidden
        or not all(isinstance(h, int) and not isinstance(h, bool) and h >= 1 for h in hidden)
    ):
        raise ValueError(f"{name} must be a non-empty tuple of ints >= 1, got {hidden!r}")


def check_positive(name: str, value: float, allow_zero: bool = False) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``value`` is a finite number > 0 (or >= 0)."""
    v = _as_real(value)
    ok = v is not None and math.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {bound}, got {value!r}")


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` unless it is a finite real number."""
    v = _as_real(value)
    if v is None or not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return v


def check_probability(name: str, value: float, low: float = 0.0, high: float = 1.0) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and ``[low, high]``."""
    v = _as_real(value)
    if v is None:
        raise ValueError(f"{name} must be a number in [{low}, {high}], got {value!r}")
    if math.isnan(v) or not low <= v <= high:
        raise ValueError(f"{name} must be in [{low}, {high}], got {value!r}")
    return v


def check_snr_db(value: float, name: str = "snr_db") -> float:
    """Validate an SNR in dB: a real number or +inf (noiseless); NaN and -inf are errors."""
    v = _as_real(value)
    if v is None or math.isnan(v) or v == -math.inf:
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


# -- tensor arguments -------------------------------------------------------------------------
def as_tensor(name: str, value: object, device: torch.device | None = None) -> Tensor:
    """``value`` itself if it is a tensor, else ``torch.as_tensor(value, device=device)`` (a
    Python number, a nested list or tuple of numbers, a NumPy array); anything else raises
    ``ValueError`` naming ``name``. A tensor is returned unchanged (no copy, no move)."""
    if isinstance(value, Tensor):
        return value
    if isinstance(value, str | bytes) or value is None:
        raise ValueError(f"{name} must be a tensor (or a number or list of numbers), got {value!r}")
    try:
        return torch.as_tensor(value, device=device)
    except (TypeError, ValueError, RuntimeError):
        raise ValueError(
            f"{name} must be a tensor (or a number or list of numbers), got {value!r}"
        ) from None


def checks_values(t: Tensor) -> bool:
    """Whether the value checks below read ``t``: on CPU only (a host sync elsewhere)."""
    return t.device.type == "cpu"


def check_last_dim(name: str, t: Tensor, n: int) -> None:
    """Raise ``ValueError`` unless ``t`` has at least one dimension and the last is ``n``."""
    if t.ndim == 0 or t.shape[-1] != n:
        raise ValueError(f"{name} must have shape [..., {n}], got shape {tuple(t.shape)}")


def check_values_in(name: str, t: Tensor, allowed: tuple[int, ...], what: str) -> None:
    """Raise ``ValueError`` (``"{name} must be {what}, got an entry ..."``) if an entry of ``t``
    is not one of the consecutive integers ``allowed`` (NaN never is). CPU tensors only
    (:func:`checks_values`); one reduction (``aminmax``) for integer and bool dtypes."""
    if not checks_values(t) or t.numel() == 0:
        return
    if t.dtype.is_floating_point or t.dtype.is_complex:
        bad = t != allowed[0]
        for a in allowed[1:]:
            bad &= t != a
        if not bool(bad.any()):
            return
    else:
        lo, hi = torch.aminmax(t if t.dtype != torch.bool else t.to(torch.uint8))
        if allowed[0] <= int(lo) and int(hi) <= allowed[-1]:
            return
        bad = (t < allowed[0]) | (t > allowed[-1])
    raise ValueError(f"{name} must be {what}, got an entry {t[bad].flatten()[0].item()!r}")


def check_all_finite(name: str, t: Tensor) -> None:
    """Raise ``ValueError`` if a floating ``t`` holds NaN or +-inf. CPU tensors only.

    One reduction on the common path: a finite sum means finite entries (a NaN or an inf makes
    the sum NaN or inf); only a non-finite sum, which an overflow can give too, reads the
    entries one by one."""
    if not (t.dtype.is_floating_point and checks_values(t)):
        return
    if math.isfinite(float(t.detach().sum())):
        return
    if not bool(torch.isfinite(t).all()):
        raise ValueError(f"{name} entries must be finite (no NaN or inf)")

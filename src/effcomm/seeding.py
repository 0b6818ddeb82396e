"""Seed derivation: every seed the package derives from a run's seed and a label.

A derived seed depends only on its parts, not on the order or the process in which they are asked
for, so a task seeds its envs, networks and evaluation alike wherever it runs.

Three forms exist because three were in use when their results were stored, and a seed is part of
every stored result: training runs, checkpoints and CSV values are reproducible from their seed
only through the exact formula that made it. Changing one form to another would change every
archived result computed with it, so each stays as it was and each call site names its own:

- :func:`sub_seed`: CRC32 of the ``repr`` of the tuple ``(seed, *parts)`` (the trainers of
  :mod:`effcomm.train`);
- :func:`joined_seed`: CRC32 of the parts joined by ``"|"`` (the experiment tasks of
  :mod:`effcomm.experiments`);
- :func:`sequence_seed`: NumPy's ``SeedSequence`` of integer parts (:mod:`effcomm.comm.train`).

``bits`` is 31 where the seed must be a non-negative ``int32`` (``numpy``, some envs) and 32
where the full CRC was stored; both are ``torch.Generator.manual_seed`` seeds.
"""

from __future__ import annotations

import zlib
from typing import Literal

import numpy as np

__all__ = ["joined_seed", "sequence_seed", "sub_seed"]

Bits = Literal[31, 32]


def _crc(text: str, bits: Bits) -> int:
    if bits not in (31, 32):
        raise ValueError(f"bits must be 31 or 32, got {bits!r}")
    crc = zlib.crc32(text.encode())
    return crc & 0x7FFFFFFF if bits == 31 else crc


def sub_seed(seed: int, *parts: object, bits: Bits = 31) -> int:
    """``zlib.crc32(repr((int(seed), *parts)))``, its low ``bits`` bits.

    Example:
        >>> sub_seed(0, "agents"), sub_seed(0, "learner", bits=32)
        (1369266164, 2992020703)
    """
    return _crc(repr((int(seed), *parts)), bits)


def joined_seed(*parts: object, bits: Bits = 31) -> int:
    """``zlib.crc32("|".join(map(str, parts)))``, its low ``bits`` bits.

    Example:
        >>> joined_seed(0, "grid.csv", 3, 0.05, bits=32)
        1802985367
    """
    return _crc("|".join(map(str, parts)), bits)


def sequence_seed(*parts: int) -> int:
    """The first 32-bit word of ``numpy.random.SeedSequence(list(parts))``.

    Example:
        >>> sequence_seed(0, 1)
        3964924996
    """
    return int(np.random.SeedSequence(list(parts)).generate_state(1)[0])

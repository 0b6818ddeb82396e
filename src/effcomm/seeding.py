"""Seeds derived from a run's seed (placeholder; unified by the agents-parts change)."""

from __future__ import annotations

import zlib

__all__ = ["sub_seed"]


def sub_seed(seed: int, *parts: object) -> int:
    """A 31-bit seed derived from ``seed`` and ``parts`` (CRC32), independent of call order."""
    return zlib.crc32(repr((int(seed), *parts)).encode()) & 0x7FFFFFFF


def joined_seed(*parts: object, bits: int = 31) -> int:
    """CRC32 of ``"|".join(map(str, parts))``, kept to its low ``bits`` bits (31 or 32)."""
    return zlib.crc32("|".join(map(str, parts)).encode()) & ((1 << bits) - 1)

"""A channel by value: what a config saves as JSON and rebuilds, and what ``--channel`` parses.

Every place that turns a channel parameter into a channel goes through :class:`ChannelSpec`: the
trainers' configs, the figure registry's rows, the run folders and the ``effcomm train`` CLI.

Example:
    >>> spec = ChannelSpec.parse("bsc:0.1")
    >>> spec
    ChannelSpec(kind='bsc', p_e=0.1, snr_db=inf, p_b=0.1, sigma_b=2.0, p_erase=0.0, p_lh=None, \
p_hh=None, time_scale='use')
    >>> ChannelSpec.from_dict(spec.to_dict()) == spec
    True
    >>> spec.build()
    BSC(p_e=0.1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from effcomm.channels.awgn import AWGN
from effcomm.channels.base import Channel
from effcomm.channels.bsc import BSC
from effcomm.channels.burst import TIME_SCALES, BurstNoise, chain_with_stationary_high
from effcomm.channels.erasure import Erasure
from effcomm.channels.mac import MultipleAccessAWGN
from effcomm.channels.noiseless import Noiseless

__all__ = ["CHANNEL_KINDS", "PARSE_HELP", "SIGMA_B", "ChannelSpec"]

#: the high-noise state's standard deviation of the bursty channel (the paper: sigma_b = 2).
SIGMA_B = 2.0
CHANNEL_KINDS = ("noiseless", "bsc", "awgn", "bn", "erasure", "mac")
#: the text syntax of :meth:`ChannelSpec.parse`.
PARSE_HELP = (
    "noiseless, bsc:P_E, awgn:SNR_DB, bn:SNR_DB:P_B[:SIGMA_B][:message] (low-state SNR; "
    "message: one burst state per message), ge:SNR_DB:P_B:P_HH[:SIGMA_B][:message] "
    "(Gilbert-Elliott, low-state SNR: stationary P(high) P_B, P(high -> high) P_HH), "
    "erasure:P, "
    "erasure:P:SNR_DB (AWGN, then erasures), mac:SNR_DB (multiple access)"
)
#: the fields each kind uses (the others keep their defaults and are left out of ``to_dict``).
_FIELDS = {
    "noiseless": (),
    "bsc": ("p_e",),
    "awgn": ("snr_db",),
    "bn": ("snr_db", "p_b", "sigma_b", "p_lh", "p_hh", "time_scale"),
    "erasure": ("p_erase", "snr_db"),
    "mac": ("snr_db",),
}
#: fields left out of ``to_dict`` at their default (the paper's chain): the dicts, and so the
#: config hashes, of the paper's channels are those written before these fields existed.
_DEFAULT_OMITTED = {"p_lh": None, "p_hh": None, "time_scale": "use"}
_ARITY = {"noiseless": (0,), "bsc": (1,), "awgn": (1,), "bn": (2, 3), "ge": (3, 4),
          "erasure": (1, 2), "mac": (1,)}  # fmt: skip


@dataclass(frozen=True)
class ChannelSpec:
    """A channel by value.

    ``kind``: "noiseless"; "bsc" (``p_e``); "awgn" (``snr_db``); "bn" (``snr_db`` of the low
    state, ``p_b``, ``sigma_b``, and beyond the paper's chain ``p_lh``, ``p_hh`` (None:
    ``p_b``) and ``time_scale``, "use" or "message", see
    :class:`~effcomm.channels.BurstNoise`); "erasure" (``p_erase``, after AWGN at ``snr_db``
    when it is finite); "mac" (multiple-access AWGN at ``snr_db``). The parameters are validated
    by the channel's own constructor, with its messages.
    """

    kind: str = "noiseless"
    p_e: float = 0.0
    snr_db: float = math.inf
    p_b: float = 0.1
    sigma_b: float = SIGMA_B
    p_erase: float = 0.0
    p_lh: float | None = None
    p_hh: float | None = None
    time_scale: str = "use"

    def __post_init__(self) -> None:
        if self.kind not in CHANNEL_KINDS:
            raise ValueError(f"channel kind must be one of {CHANNEL_KINDS}, got {self.kind!r}")
        self.build()  # validates the parameters with the channel's own messages

    @classmethod
    def bn_from_expected_snr(
        cls,
        snr_db: float,
        p_b: float,
        sigma_b: float = SIGMA_B,
        *,
        p_hh: float | None = None,
        time_scale: str = "use",
    ) -> ChannelSpec:
        """The "bn" spec whose *expected* SNR (the paper's equation) is ``snr_db``.

        ``p_hh=None`` and ``time_scale="use"`` give the paper's chain; a ``p_hh`` gives the
        Gilbert-Elliott chain with that memory and stationary P(high) ``p_b``
        (:meth:`BurstNoise.from_expected_snr`).
        """
        ch = BurstNoise.from_expected_snr(snr_db, p_b, sigma_b, p_hh=p_hh, time_scale=time_scale)
        p_lh = None if p_hh is None else ch.p_lh
        return cls("bn", snr_db=ch.low_snr_db, p_b=p_b, sigma_b=sigma_b, p_lh=p_lh,
                   p_hh=None if p_hh is None else ch.p_hh, time_scale=time_scale)  # fmt: skip

    @classmethod
    def parse(cls, text: str) -> ChannelSpec:
        """``"bsc:0.1"`` -> ``ChannelSpec("bsc", p_e=0.1)`` (the syntax is :data:`PARSE_HELP`).

        Raises:
            ValueError: naming the text and the syntax.
        """
        parts = str(text).strip().lower().split(":")
        kind, args = parts[0], parts[1:]
        time_scale = "use"
        if kind in ("bn", "ge") and args and args[-1] in TIME_SCALES:
            time_scale = args.pop()
        try:
            v = [float(a) for a in args]
        except ValueError:
            raise ValueError(f"bad number in {text!r}; expected {PARSE_HELP}") from None
        if kind not in _ARITY or len(v) not in _ARITY[kind]:
            raise ValueError(f"channel must be one of {PARSE_HELP}; got {text!r}")
        if kind == "bsc":
            return cls("bsc", p_e=v[0])
        if kind in ("awgn", "mac"):
            return cls(kind, snr_db=v[0])
        if kind == "bn":
            return cls("bn", snr_db=v[0], p_b=v[1], sigma_b=v[2] if len(v) == 3 else SIGMA_B,
                       time_scale=time_scale)  # fmt: skip
        if kind == "ge":
            p_lh, p_hh = chain_with_stationary_high(v[1], v[2])
            return cls("bn", snr_db=v[0], p_b=v[1], sigma_b=v[3] if len(v) == 4 else SIGMA_B,
                       p_lh=p_lh, p_hh=p_hh, time_scale=time_scale)  # fmt: skip
        if kind == "erasure":
            return cls("erasure", p_erase=v[0], snr_db=v[1] if len(v) == 2 else math.inf)
        return cls()

    def build(self) -> Channel:
        """A fresh channel module (its randomness comes from the caller's generator)."""
        if self.kind == "bsc":
            return BSC(self.p_e)
        if self.kind == "awgn":
            return AWGN(self.snr_db)
        if self.kind == "bn":
            return BurstNoise(self.snr_db, self.p_b, self.sigma_b, self.p_lh, self.p_hh,
                              time_scale=self.time_scale)  # fmt: skip
        if self.kind == "erasure":
            inner = AWGN(self.snr_db) if math.isfinite(self.snr_db) else None
            return Erasure(self.p_erase, inner=inner)
        if self.kind == "mac":
            return MultipleAccessAWGN(self.snr_db)
        return Noiseless()

    @property
    def binary_only(self) -> bool:
        """True when the channel takes +-1 inputs only (BSC)."""
        return self.kind == "bsc"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``kind`` and the fields it uses (``inf`` as the string "inf"); the bursty
        channel's ``p_lh``, ``p_hh`` and ``time_scale`` only where they leave the paper's chain."""
        d: dict[str, Any] = {"kind": self.kind}
        for name in _FIELDS[self.kind]:
            value = getattr(self, name)
            if name in _DEFAULT_OMITTED and value == _DEFAULT_OMITTED[name]:
                continue
            d[name] = "inf" if isinstance(value, float) and math.isinf(value) else value
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ChannelSpec:
        """Inverse of :meth:`to_dict`; also reads dicts that hold every field."""
        kw = dict(d)
        if "snr_db" in kw:
            kw["snr_db"] = float(kw["snr_db"])
        return cls(**kw)

    def label(self) -> str:
        """A short human-readable name, e.g. ``"BSC(p_e=0.1)"``."""
        if self.kind == "bsc":
            return f"BSC(p_e={self.p_e:g})"
        if self.kind == "awgn":
            return f"AWGN({self.snr_db:g} dB)"
        if self.kind == "bn":
            memory = "" if self.p_hh is None else f", p_hh={self.p_hh:g}"
            memory += "" if self.p_lh is None else f", p_lh={self.p_lh:.4g}"
            scale = "" if self.time_scale == "use" else f", state per {self.time_scale}"
            return f"BN({self.snr_db:g} dB, p_b={self.p_b:g}{memory}{scale})"
        if self.kind == "erasure":
            inner = f", AWGN {self.snr_db:g} dB" if math.isfinite(self.snr_db) else ""
            return f"Erasure(p={self.p_erase:g}{inner})"
        if self.kind == "mac":
            return f"MAC({self.snr_db:g} dB)"
        return "noiseless"

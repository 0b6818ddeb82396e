"""Channels: batched, device-agnostic, seeded. ``y = channel(x)``, ``x: [batch, ..., M]``."""

from effcomm.channels.awgn import AWGN
from effcomm.channels.base import (
    Channel,
    bpsk,
    hard_decision,
    noise_var_from_snr_db,
    power_normalize,
    snr_db_from_noise_var,
)
from effcomm.channels.bsc import BSC
from effcomm.channels.burst import BurstNoise
from effcomm.channels.erasure import Erasure
from effcomm.channels.mac import MultipleAccessAWGN
from effcomm.channels.noiseless import Noiseless
from effcomm.channels.spec import SIGMA_B, ChannelSpec

__all__ = [
    "AWGN",
    "BSC",
    "SIGMA_B",
    "BurstNoise",
    "Channel",
    "ChannelSpec",
    "Erasure",
    "MultipleAccessAWGN",
    "Noiseless",
    "bpsk",
    "hard_decision",
    "noise_var_from_snr_db",
    "power_normalize",
    "snr_db_from_noise_var",
]

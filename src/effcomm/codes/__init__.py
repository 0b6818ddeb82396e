"""Channel codes and move-to-message mappings."""

from effcomm.codes.hamming import (
    G,
    H,
    Hamming74,
    bits_to_int,
    bler_bsc,
    bler_hard_awgn,
    int_to_bits,
)
from effcomm.codes.mappings import DIRECTIONS, MOVE_LIST, MoveMapping, hc_mapping, rc_mapping

__all__ = [
    "DIRECTIONS",
    "MOVE_LIST",
    "G",
    "H",
    "Hamming74",
    "MoveMapping",
    "bits_to_int",
    "bler_bsc",
    "bler_hard_awgn",
    "hc_mapping",
    "int_to_bits",
    "rc_mapping",
]

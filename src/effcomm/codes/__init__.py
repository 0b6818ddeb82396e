"""Channel codes and move-to-message mappings."""

from effcomm.codes.best_found import best_found_code
from effcomm.codes.distance import (
    DistanceProfile,
    distance_histogram,
    distance_profile,
    union_bound_bler,
)
from effcomm.codes.hamming import (
    G,
    H,
    Hamming74,
    bits_to_int,
    bler_bsc,
    bler_hard_awgn,
    extended_hamming_codebook,
    int_to_bits,
    nearest_codeword,
)
from effcomm.codes.mappings import DIRECTIONS, MOVE_LIST, MoveMapping, hc_mapping, rc_mapping

__all__ = [
    "DIRECTIONS",
    "MOVE_LIST",
    "DistanceProfile",
    "G",
    "H",
    "Hamming74",
    "MoveMapping",
    "best_found_code",
    "bits_to_int",
    "bler_bsc",
    "bler_hard_awgn",
    "distance_histogram",
    "distance_profile",
    "extended_hamming_codebook",
    "hc_mapping",
    "int_to_bits",
    "nearest_codeword",
    "rc_mapping",
    "union_bound_bler",
]

"""The (7,4) Hamming code: encoding, syndrome decoding and soft-decision ML decoding.

Systematic form ``c = [d | p]`` with ``G = [I_4 | P]`` and ``H = [P^T | I_3]``. Messages are
integers 0..15 (bit ``i`` of the integer is data bit ``i``) or their ``[..., 4]`` bits; codewords
are ``[..., 7]`` bits. Channel symbols are BPSK, bit 0 -> +1 (see :func:`effcomm.channels.bpsk`).

What :class:`Hamming74` accepts (anything else raises ``ValueError`` naming the argument): each
argument is a tensor, or a number or (nested) list that is converted to one. Messages are of an
integer dtype (not bool) with values 0..15; bits (:meth:`~Hamming74.encode_bits`,
:meth:`~Hamming74.decode_hard`) are 0/1 of any real or bool dtype with last dimension 4 or 7;
channel outputs (:meth:`~Hamming74.decode_hard_symbols`, :meth:`~Hamming74.decode_soft`,
:meth:`~Hamming74.decode_ml`) are finite reals with last dimension 7. Shapes and dtypes are
checked everywhere; values (range, NaN) on CPU tensors only, where the check is one vectorised
reduction, since on an accelerator it would cost a host sync per call
(:func:`effcomm.checks.checks_values`).
"""

from __future__ import annotations

import itertools
import math

import torch
from torch import Tensor

from effcomm.channels import Channel
from effcomm.checks import (
    as_tensor,
    check_all_finite,
    check_last_dim,
    check_values_in,
)

__all__ = [
    "G",
    "H",
    "Hamming74",
    "bits_to_int",
    "bler_bsc",
    "bler_hard_awgn",
    "extended_hamming_codebook",
    "int_to_bits",
    "nearest_codeword",
]

_P = [[1, 1, 0], [1, 0, 1], [0, 1, 1], [1, 1, 1]]
#: Generator matrix ``[4, 7]``.
G = torch.tensor([[int(i == j) for j in range(4)] + _P[i] for i in range(4)])
#: Parity-check matrix ``[3, 7]``.
H = torch.tensor([[_P[j][i] for j in range(4)] + [int(i == j) for j in range(3)] for i in range(3)])


def int_to_bits(m: Tensor, n: int) -> Tensor:
    """Integers ``[...]`` -> little-endian bits ``[..., n]`` (long)."""
    shifts = torch.arange(n, device=m.device)
    return (m.long().unsqueeze(-1) >> shifts) & 1


def bits_to_int(bits: Tensor) -> Tensor:
    """Little-endian bits ``[..., n]`` -> integers ``[...]`` (long)."""
    n = bits.shape[-1]
    weights = 1 << torch.arange(n, device=bits.device)
    return (bits.long() * weights).sum(-1)


def bler_bsc(p: float) -> float:
    """Exact BLER of Hamming(7,4) with syndrome decoding on a BSC(p): ``1-(1-p)^7-7p(1-p)^6``.

    The code is perfect, so decoding fails exactly when two or more of the seven bits flip.
    """
    return 1.0 - (1.0 - p) ** 7 - 7.0 * p * (1.0 - p) ** 6


def bler_hard_awgn(snr_db: float) -> float:
    """Exact BLER of BPSK Hamming(7,4), hard decisions, over AWGN: ``bler_bsc(Q(1/sigma))``."""
    sigma = math.sqrt(10.0 ** (-snr_db / 10.0))
    p = 0.5 * math.erfc(1.0 / (sigma * math.sqrt(2.0)))
    return bler_bsc(p)


class Hamming74:
    """Hamming(7,4) with table-driven encoding and decoding, on any device.

    Tables:
        ``codebook``: ``[16, 7]`` codeword bits of each message.
        ``symbols``: ``[16, 7]`` their BPSK symbols (+-1).
        ``hard_table``: ``[128, ...]`` the message that syndrome decoding gives for each received
        7-bit word (as an integer, little-endian), built from :meth:`syndrome` below.

    Example:
        >>> code = Hamming74()
        >>> c = code.encode(torch.tensor([5]))
        >>> int(code.decode_hard(c ^ torch.tensor([[0, 0, 1, 0, 0, 0, 0]]))[0])
        5
    """

    n = 7
    k = 4

    def __init__(self, device: torch.device | str = "cpu") -> None:
        self.device = torch.device(device)
        self.G = G.to(self.device)
        self.H = H.to(self.device)
        messages = torch.arange(16, device=self.device)
        self.codebook = (int_to_bits(messages, 4) @ self.G) % 2  # [16, 7]
        self.symbols = 1.0 - 2.0 * self.codebook.float()  # [16, 7]
        words = int_to_bits(torch.arange(128, device=self.device), 7)  # [128, 7]
        self.hard_table = self._syndrome_decode(words)  # [128]
        self._weights = 1 << torch.arange(7, device=self.device)

    def to(self, device: torch.device | str) -> Hamming74:
        """A copy of the code with its tables on ``device``."""
        return Hamming74(device)

    # -- argument checks ------------------------------------------------------------------------
    def _message(self, message: Tensor | int | list) -> Tensor:
        m = as_tensor("message", message, self.device)
        if m.dtype == torch.bool or m.dtype.is_floating_point or m.dtype.is_complex:
            raise ValueError(
                f"message must be integers 0..15 (an integer tensor), got dtype {m.dtype}"
            )
        check_values_in("message", m, tuple(range(16)), "integers 0..15")
        return m

    @staticmethod
    def _bits(name: str, bits: Tensor | list, n: int) -> Tensor:
        b = as_tensor(name, bits)
        check_last_dim(name, b, n)
        check_values_in(name, b, (0, 1), "bits 0 or 1")
        return b

    @staticmethod
    def _outputs(y: Tensor | list) -> Tensor:
        y = as_tensor("y", y)
        if y.dtype == torch.bool or y.dtype.is_complex:
            raise ValueError(f"y must be real channel outputs, got dtype {y.dtype}")
        check_last_dim("y", y, 7)
        check_all_finite("y", y)
        return y

    # -- encoding -------------------------------------------------------------------------------
    def encode(self, message: Tensor | int | list) -> Tensor:
        """Message integers ``[...]`` (0..15) -> codeword bits ``[..., 7]``."""
        return self.codebook[self._message(message)]

    def encode_bits(self, bits: Tensor | list) -> Tensor:
        """Data bits ``[..., 4]`` (0/1) -> codeword bits ``[..., 7]`` (``c = d G mod 2``)."""
        return (self._bits("bits", bits, 4).long() @ self.G) % 2

    def modulate(self, message: Tensor | int | list) -> Tensor:
        """Message integers ``[...]`` (0..15) -> BPSK symbols ``[..., 7]`` of their codewords."""
        return self.symbols[self._message(message)]

    # -- hard decisions -------------------------------------------------------------------------
    def syndrome(self, word: Tensor) -> Tensor:
        """Received bits ``[..., 7]`` -> syndrome bits ``[..., 3]`` (``s = H r^T mod 2``)."""
        return (word.long() @ self.H.T) % 2

    def _syndrome_decode(self, word: Tensor) -> Tensor:
        """The textbook decoder: the syndrome equals the column of H at the error position."""
        s = self.syndrome(word)  # [B, 3]
        columns = self.H.T  # [7, 3]: column j of H
        match = (s.unsqueeze(-2) == columns).all(-1)  # [B, 7]
        error = match.long()  # at most one True: all columns of H are distinct and nonzero
        corrected = word.long() ^ error
        return bits_to_int(corrected[..., :4])

    def decode_hard(self, word: Tensor) -> Tensor:
        """Syndrome decoding: received bits ``[..., 7]`` -> message integers ``[...]``.

        Corrects any single bit error. Uses the 128-entry table built by the syndrome decoder.
        ``word`` holds bits 0/1 (any real or bool dtype), last dimension 7.
        """
        word = self._bits("word", word, 7)
        return self.hard_table[(word.long() * self._weights).sum(-1)]

    def decode_hard_symbols(self, y: Tensor) -> Tensor:
        """Finite BPSK outputs ``[..., 7]`` -> hard decisions (``y < 0`` is 1) -> syndrome
        decoding."""
        y = self._outputs(y)
        return self.hard_table[((y < 0).long() * self._weights).sum(-1)]

    # -- soft decisions -------------------------------------------------------------------------
    def decode_soft(self, y: Tensor) -> Tensor:
        """Soft-decision maximum-likelihood decoding of BPSK outputs over AWGN.

        With equal-energy codewords, ML is the maximum correlation ``<y, s_m>``.

        Args:
            y: ``[..., 7]`` finite real channel outputs.

        Returns:
            ``[...]`` message integers.
        """
        y = self._outputs(y)
        return (y @ self.symbols.to(y.dtype).T).argmax(-1)

    def decode_ml(self, y: Tensor, channel: Channel) -> Tensor:
        """Maximum-likelihood decoding with a known channel: ``argmax_m log p(y | s_m)``.

        Args:
            y: ``[B, 7]`` finite channel outputs of BPSK codewords.
            channel: a :class:`~effcomm.channels.Channel` with ``log_likelihood``.

        Returns:
            ``[B]`` message integers. Over AWGN this equals :meth:`decode_soft`.
        """
        y = self._outputs(y)
        if not isinstance(channel, Channel):
            raise ValueError(f"channel must be an effcomm Channel, got {channel!r}")
        return channel.log_likelihood(y, self.symbols.to(y.dtype)).argmax(-1)

    # -- properties -----------------------------------------------------------------------------
    def minimum_distance(self) -> int:
        """The minimum Hamming distance between distinct codewords (3 for this code)."""
        cb = self.codebook
        return min(int((cb[i] ^ cb[j]).sum()) for i, j in itertools.combinations(range(16), 2))


def extended_hamming_codebook(n: int) -> Tensor:
    """``[16, n]`` codeword bits of Hamming(7,4) extended by ``n - 7`` parity bits (``n >= 7``).

    Each added bit is the parity of a subset of the 4 data bits, chosen greedily (one bit at a
    time, over the 15 nonempty subsets) to maximise the minimum distance and then to minimise the
    number of codewords at that distance; ties go to the smallest subset mask. ``n = 7`` is
    Hamming(7,4) itself, ``n = 8`` its extended (8,4,4) code, ``n = 10`` a (10,4,4) code (the
    largest minimum distance of any binary (10,4) code, by the Griesmer bound). The code is
    linear, and its first 7 columns are Hamming(7,4). This is the code of a fixed scout that
    decodes ``M = n`` channel uses (``effcomm.train.guided_robot``).
    """
    if not isinstance(n, int) or isinstance(n, bool) or not 7 <= n <= 64:
        raise ValueError(f"n must be an integer in [7, 64], got {n!r}")
    data = int_to_bits(torch.arange(16), 4)  # [16, 4]
    codebook = (data @ G) % 2  # [16, 7]
    for _ in range(n - 7):
        best = None
        for mask in range(1, 16):
            bit = (data @ int_to_bits(torch.tensor(mask), 4)) % 2  # [16]
            weights = torch.cat([codebook, bit[:, None]], 1)[1:].sum(1)  # nonzero codewords
            d = int(weights.min())
            key = (-d, int((weights == d).sum()))
            if best is None or key < best[0]:
                best = (key, bit)
        codebook = torch.cat([codebook, best[1][:, None]], 1)
    return codebook


def nearest_codeword(words: Tensor, codebook: Tensor) -> Tensor:
    """Minimum-Hamming-distance decoding: bits ``[..., n]`` -> message integers ``[...]``.

    ``codebook`` is ``[16, n]``; of equally near codewords the one of the smallest message wins.
    On a perfect code such as Hamming(7,4) this is syndrome decoding.
    """
    distance = (words.long().unsqueeze(-2) ^ codebook.to(words.device)).sum(-1)  # [..., 16]
    return distance.argmin(-1)

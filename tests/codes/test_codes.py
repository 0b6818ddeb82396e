"""Hamming(7,4) and the move-to-message mappings."""

from __future__ import annotations

import itertools
import math

import pytest
import torch

from effcomm.channels import AWGN, BSC
from effcomm.codes import (
    DIRECTIONS,
    MOVE_LIST,
    Hamming74,
    bits_to_int,
    bler_bsc,
    bler_hard_awgn,
    hc_mapping,
    int_to_bits,
    rc_mapping,
)

K_SE = 4.0  # tolerance in standard errors


@pytest.fixture(scope="module")
def code() -> Hamming74:
    return Hamming74()


def test_codewords_are_in_the_null_space_of_H(code):
    assert torch.equal(code.syndrome(code.codebook), torch.zeros(16, 3, dtype=torch.long))
    assert torch.equal(code.encode_bits(int_to_bits(torch.arange(16), 4)), code.codebook)
    assert torch.equal(bits_to_int(int_to_bits(torch.arange(128), 7)), torch.arange(128))


def test_minimum_distance_is_three(code):
    assert code.minimum_distance() == 3
    weights = code.codebook.sum(-1).tolist()
    assert sorted(weights) == sorted([0, 7] + [3] * 7 + [4] * 7)


def test_every_single_error_is_corrected(code):
    m = torch.arange(16).repeat_interleave(7)  # [112]
    err = torch.eye(7, dtype=torch.long).repeat(16, 1)  # [112, 7]
    received = code.encode(m) ^ err
    assert torch.equal(code.decode_hard(received), m)
    assert torch.equal(code.decode_hard(code.encode(torch.arange(16))), torch.arange(16))


def test_table_decoder_equals_syndrome_decoder(code):
    words = int_to_bits(torch.arange(128), 7)
    assert torch.equal(code.decode_hard(words), code._syndrome_decode(words))
    # Every word is within distance 1 of exactly one codeword: a perfect code.
    dist = (words[:, None, :] ^ code.codebook[None]).sum(-1)
    assert torch.equal((dist <= 1).sum(-1), torch.ones(128, dtype=torch.long))
    assert torch.equal(code.decode_hard(words), dist.argmin(-1))


def test_hard_decisions_on_symbols(code):
    y = code.modulate(torch.arange(16)) * 0.3
    assert torch.equal(code.decode_hard_symbols(y), torch.arange(16))
    assert torch.equal(code.decode_soft(y), torch.arange(16))


def _mc_bler(code, channel, decode, n, seed=0):
    gen = torch.Generator().manual_seed(seed)
    m = torch.randint(16, (n,), generator=gen)
    y = channel(code.modulate(m), generator=gen)
    return (decode(y) != m).double().mean().item()


@pytest.mark.parametrize("p", [0.02, 0.1, 0.2])
def test_bsc_bler_matches_closed_form(code, p):
    n = 400_000
    exact = bler_bsc(p)
    assert exact == pytest.approx(1 - (1 - p) ** 7 - 7 * p * (1 - p) ** 6)
    est = _mc_bler(code, BSC(p), code.decode_hard_symbols, n)
    assert abs(est - exact) <= K_SE * math.sqrt(exact * (1 - exact) / n)  # n = 4e5 blocks


@pytest.mark.parametrize("snr_db", [0.0, 3.0, 6.0])
def test_bpsk_awgn_hard_bler_matches_closed_form(code, snr_db):
    n = 400_000
    sigma = math.sqrt(10 ** (-snr_db / 10))
    p = 0.5 * math.erfc(1 / (sigma * math.sqrt(2)))  # Q(1 / sigma)
    exact = bler_hard_awgn(snr_db)
    assert exact == pytest.approx(bler_bsc(p))
    est = _mc_bler(code, AWGN(snr_db), code.decode_hard_symbols, n)
    assert abs(est - exact) <= K_SE * math.sqrt(exact * (1 - exact) / n)


def test_soft_ml_beats_hard_decisions(code):
    n = 200_000
    ch = AWGN(3.0)
    hard = _mc_bler(code, ch, code.decode_hard_symbols, n, seed=1)
    soft = _mc_bler(code, ch, code.decode_soft, n, seed=1)
    ml = _mc_bler(code, ch, lambda y: code.decode_ml(y, ch), n, seed=1)
    assert soft == ml  # over AWGN, ML is maximum correlation
    se = math.sqrt(hard * (1 - hard) / n)
    assert soft < hard - 10 * se  # about 2 dB of coding gain at 3 dB


# -- mappings -----------------------------------------------------------------------------------


def _direction_and_length(move: int) -> tuple[int, int]:
    dx, dy = MOVE_LIST[move]
    length = max(abs(dx), abs(dy))
    return DIRECTIONS.index((dx // length, dy // length)), length


def test_hc_mapping_promised_adjacency():
    """HC: the two lengths of a direction, and directions 45 degrees apart, are one bit apart."""
    hc = hc_mapping()
    msg = hc.move_to_message.tolist()

    def bits_apart(a: int, b: int) -> int:
        return bin(msg[a] ^ msg[b]).count("1")

    for a, b in itertools.combinations(range(16), 2):
        (da, la), (db, lb) = _direction_and_length(a), _direction_and_length(b)
        turn = min((da - db) % 8, (db - da) % 8)
        if da == db or (la == lb and turn == 1):  # same direction, other length
            assert bits_apart(a, b) == 1
    similar = 0
    for move, bit in itertools.product(range(16), range(4)):
        other = hc.message_to_move[msg[move] ^ (1 << bit)].item()
        (d0, _), (d1, _) = _direction_and_length(move), _direction_and_length(other)
        similar += min((d0 - d1) % 8, (d1 - d0) % 8) <= 1
    assert similar == 48  # of the 64 single-bit errors, as the module docstring states


def _mean_single_bit_displacement(mapping) -> float:
    moves = torch.tensor(MOVE_LIST, dtype=torch.float64)
    total = 0.0
    for move, bit in itertools.product(range(16), range(4)):
        wrong = mapping.message_to_move[mapping.move_to_message[move] ^ (1 << bit)]
        total += (moves[move] - moves[wrong]).norm().item()
    return total / 64


def test_hc_single_bit_errors_land_closer_than_random_mappings():
    hc = _mean_single_bit_displacement(hc_mapping())
    rc = torch.tensor([_mean_single_bit_displacement(rc_mapping(s)) for s in range(200)])
    assert hc < rc.min().item()


def test_rc_mapping_is_a_seeded_permutation():
    a, b, c = rc_mapping(3), rc_mapping(3), rc_mapping(4)
    assert torch.equal(a.move_to_message, b.move_to_message)
    assert not torch.equal(a.move_to_message, c.move_to_message)
    assert torch.equal(a.message_to_move[a.move_to_message], torch.arange(16))
    assert sorted(a.move_to_message.tolist()) == list(range(16))


@pytest.mark.parametrize("n", [7, 8, 10, 11])
def test_extended_hamming_codebook_is_linear_and_extends_hamming(n):
    from effcomm.codes import extended_hamming_codebook

    cb = extended_hamming_codebook(n)
    assert cb.shape == (16, n)
    assert torch.equal(cb[:, :7], Hamming74().codebook)
    # linear: the sum of two codewords of messages a, b is the codeword of a XOR b
    a, b = torch.meshgrid(torch.arange(16), torch.arange(16), indexing="ij")
    assert torch.equal(cb[a] ^ cb[b], cb[a ^ b])
    d = int(cb[1:].sum(1).min())
    # the best binary (n,4) codes (Griesmer bound): d = 3, 4, 4, 5 for n = 7, 8, 10, 11
    assert d == {7: 3, 8: 4, 10: 4, 11: 5}[n]


def test_nearest_codeword_corrects_what_the_distance_allows():
    from effcomm.codes import extended_hamming_codebook, nearest_codeword

    cb = extended_hamming_codebook(11)  # d = 5: any 2 errors are corrected
    messages = torch.arange(16).repeat_interleave(55)
    pairs = torch.combinations(torch.arange(11), 2)  # [55, 2]
    error = torch.zeros(16 * 55, 11, dtype=torch.long)
    rows = torch.arange(16 * 55)
    error[rows, pairs.repeat(16, 1)[:, 0]] = 1
    error[rows, pairs.repeat(16, 1)[:, 1]] = 1
    assert torch.equal(nearest_codeword(cb[messages] ^ error, cb), messages)


@pytest.mark.parametrize("n", [6, 65, 7.0])
def test_extended_hamming_codebook_rejects_bad_lengths(n):
    from effcomm.codes import extended_hamming_codebook

    with pytest.raises(ValueError, match="n must be"):
        extended_hamming_codebook(n)


# -- argument checks (issue 24): each bad input a ValueError naming the argument ---------------
@pytest.mark.parametrize(
    ("message", "shown"),
    [(torch.tensor([-1]), -1), (16, 16), (torch.tensor([3, 16]), 16), ([-1], -1)],
)
@pytest.mark.parametrize("method", ["encode", "modulate"])
def test_encode_rejects_messages_outside_0_to_15(code, method, message, shown):
    with pytest.raises(
        ValueError, match=rf"^message must be integers 0\.\.15, got an entry {shown}$"
    ):
        getattr(code, method)(message)


@pytest.mark.parametrize(
    "message", [torch.tensor([1.0]), 2.0, torch.tensor([True]), "5", None, [[1], [2, 3]]]
)
def test_encode_rejects_messages_that_are_not_integers(code, message):
    with pytest.raises(ValueError, match=r"^message must be "):
        code.encode(message)


def test_encode_and_modulate_take_ints_and_lists(code):
    assert torch.equal(code.encode(5), code.codebook[5])
    assert torch.equal(code.encode([5, 3]), code.encode(torch.tensor([5, 3])))
    assert torch.equal(code.modulate([[0, 15]]), code.symbols[torch.tensor([[0, 15]])])


@pytest.mark.parametrize("shape", [(), (6,), (2, 8), (7, 1)])
@pytest.mark.parametrize(
    "method", ["decode_hard", "decode_hard_symbols", "decode_soft", "decode_ml"]
)
def test_decoders_reject_a_last_dimension_other_than_7(code, method, shape):
    args = (AWGN(5.0),) if method == "decode_ml" else ()
    name = "word" if method == "decode_hard" else "y"
    with pytest.raises(ValueError, match=rf"^{name} must have shape \[\.\.\., 7\], got shape"):
        getattr(code, method)(torch.zeros(shape, dtype=torch.long), *args)


@pytest.mark.parametrize("value", [-1, 2])
def test_decode_hard_rejects_values_other_than_bits(code, value):
    with pytest.raises(ValueError, match=rf"^word must be bits 0 or 1, got an entry {value}$"):
        code.decode_hard(torch.full((3, 7), value))
    with pytest.raises(ValueError, match=r"^word must be bits 0 or 1, got an entry nan$"):
        code.decode_hard(torch.full((7,), math.nan))


def test_encode_bits_rejects_bad_bits(code):
    with pytest.raises(ValueError, match=r"^bits must have shape \[\.\.\., 4\]"):
        code.encode_bits(torch.zeros(7, dtype=torch.long))
    with pytest.raises(ValueError, match=r"^bits must be bits 0 or 1, got an entry 2$"):
        code.encode_bits(torch.tensor([0, 1, 2, 0]))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("method", ["decode_hard_symbols", "decode_soft", "decode_ml"])
def test_soft_and_symbol_decoders_reject_non_finite_outputs(code, method, bad):
    y = torch.ones(4, 7)
    y[2, 3] = bad
    args = (AWGN(5.0),) if method == "decode_ml" else ()
    with pytest.raises(ValueError, match=r"^y entries must be finite"):
        getattr(code, method)(y, *args)


def test_decoders_take_lists_and_reject_other_objects(code):
    word = [1, 0, 1, 0, 1, 0, 1]
    assert torch.equal(code.decode_hard(word), code.decode_hard(torch.tensor(word)))
    y = [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0]
    assert torch.equal(code.decode_soft(y), code.decode_soft(torch.tensor(y)))
    assert torch.equal(code.decode_hard_symbols(y), code.decode_soft(y))
    with pytest.raises(ValueError, match=r"^y must be a tensor"):
        code.decode_soft("1010101")
    with pytest.raises(ValueError, match=r"^y must be real channel outputs, got dtype torch.bool"):
        code.decode_soft(torch.ones(7, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"^channel must be an effcomm Channel, got None$"):
        code.decode_ml(torch.ones(2, 7), None)

"""effcomm.seeding: the derived seeds of stored results, pinned to the formulas that made them."""

import zlib

import numpy as np
import pytest

from effcomm.seeding import joined_seed, sequence_seed, sub_seed


def test_sub_seed_pins_the_trainers_formulas():
    # train/guided_robot.py: crc32(repr((int(seed), *parts))) & 0x7FFFFFFF
    assert sub_seed(0, "agents") == 1369266164
    assert sub_seed(0, "env", 3) == 1577268769
    assert sub_seed(7, "eval", "fig6", 0.05, 0.1) == 1012376466
    # train/channel_coding.py: the full 32-bit CRC, and the env seeds' CRC % 2**31
    assert [sub_seed(0, "learner", bits=32), sub_seed(1, "init", bits=32)] == [
        2992020703,
        3273189177,
    ]
    assert sub_seed(2, "eval", bits=32) == 3640433189
    assert sub_seed(0, "env", 1) == 1815434403


def test_joined_seed_pins_the_experiments_formulas():
    # experiments/grid_columns.py: crc32("|".join(map(str, (seed, *parts)))) % 2**31
    assert joined_seed(0, "noiseless", 0.05) == 1350500480
    assert joined_seed(1, "bsc_grid_world.csv", "BINARY") == 428813480
    # experiments/points.py: crc32(f"{seed}|{file}|{row}|{delta}"), unmasked
    assert joined_seed(0, "awgn_grid_world.csv", 4, 0.0, bits=32) == 123138445
    assert joined_seed(1, "ch_coding.csv", "DDPG", bits=32) == 214871223


def test_sequence_seed_pins_the_comm_trainers_formula():
    assert [sequence_seed(0, 0), sequence_seed(0, 1, 1), sequence_seed(5, 3)] == [
        2968811710,
        901243215,
        727168946,
    ]


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**40])
@pytest.mark.parametrize("parts", [(), ("env", 0), ("eval", "fig", 0.1, None), (3.5, 2)])
def test_forms_equal_the_old_expressions(seed, parts):
    crc_repr = zlib.crc32(repr((seed, *parts)).encode())
    assert sub_seed(seed, *parts) == crc_repr & 0x7FFFFFFF == crc_repr % 2**31
    assert sub_seed(seed, *parts, bits=32) == crc_repr
    joined = "|".join(map(str, (seed, *parts)))
    assert joined_seed(seed, *parts) == zlib.crc32(joined.encode()) % 2**31
    assert joined_seed(seed, *parts, bits=32) == zlib.crc32(joined.encode())
    ints = [seed, *(p for p in parts if isinstance(p, int))]
    assert sequence_seed(*ints) == int(np.random.SeedSequence(ints).generate_state(1)[0])


def test_bits_must_be_31_or_32():
    with pytest.raises(ValueError, match="bits must be 31 or 32"):
        sub_seed(0, bits=16)

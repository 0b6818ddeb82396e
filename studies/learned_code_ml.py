"""Where a learned BINARY team over AWGN loses to separation with soft decisions: its code, its
scout as a decoder, or its moves.

For one trained member (a ``rowN`` folder of a BINARY-guide column of awgn_grid_world, or of
bsc_grid_world, where "soft" below is the syndrome decoder, ML over a BSC) this plays four
teams on the same episodes (one env seed) and prints their mean steps:

- ``learned``: the team as trained (guide -> channel -> learned scout);
- ``learned code, correlation decoder``: the learned guide's words, the scout replaced by the
  maximum correlation over the words the guide uses (ML over AWGN among equal-energy words,
  no SNR needed), each word read as the move the learned scout gives it without noise;
- ``learned moves, Hamming(7,4) soft``: the move the team makes noiselessly in each state
  (the scout's answer to the guide's word), sent with Hamming(7,4), the HC mapping, and ML
  decoding: the learned policy with separation's code;
- ``HAMMING (HC, SOFT)`` (when ``--noiseless`` names the noiseless DQN's run folder): the
  noiseless DQN's moves with the same code and decoder, the column of awgn_grid_world.

and the learned code's structure: words used, moves they mean, and the Hamming distance
between the closest two words that mean different moves.

    A=archive/awgn_grid_world_default/runs/awgn_grid_world/binary_ctde_fast_scout_alternating
    OMP_NUM_THREADS=1 .venv/bin/python studies/learned_code_ml.py $A/default-s0/row{0,1,2} \\
        --noiseless OUT/runs/noiseless_dqn/default-s0-delta0
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import NamedTuple

import torch

from effcomm.baselines.separation import HammingSeparation
from effcomm.codes import hc_mapping
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.evaluation import episode_lengths
from effcomm.train.guided_robot import load_trained
from effcomm.train.guided_robot.observations import guide_observation_table


class LearnedCode(NamedTuple):
    """What a one-member BINARY team plays without noise."""

    words: torch.Tensor  # [L^4] the guide's word index in each state (pair id)
    meaning: torch.Tensor  # [2^M] the scout's move for each noiseless word
    symbols: torch.Tensor  # [2^M, M] the BPSK symbols of each word


def code_of(run) -> LearnedCode:
    """The team's :class:`LearnedCode`."""
    c = run.config
    if c.guide != "binary":
        raise SystemExit("learned_code_ml.py: the team's guide must be BINARY")
    symbols = message_index_to_symbols(torch.arange(2**c.M), c.M)
    with torch.no_grad():
        words = run.guide(guide_observation_table(c.L)[None])[0].argmax(-1)
    return LearnedCode(words, run.decode(symbols), symbols)  # decode: the scout's own view


class CorrelationDecoder:
    """The learned guide, the scout replaced by the maximum correlation over the used words."""

    def __init__(self, run, code: LearnedCode) -> None:
        self.run = run
        used = torch.unique(code.words)  # [W]
        self.book = code.symbols[used].float()  # [W, M]
        self.moves = code.meaning[used]  # [W]

    def __call__(self, env) -> torch.Tensor:
        y = env.transmit(self.run.message(env))  # [N, M]
        return self.moves[(y.float() @ self.book.T).argmax(-1)]


def learned_policy(code: LearnedCode, L: int) -> torch.Tensor:
    """``[L^2, L^2]`` the team's noiseless move, indexed ``[treasure_cell, scout_cell]``."""
    return code.meaning[code.words].reshape(L * L, L * L)  # pair id = treasure * L^2 + scout


def min_distance_between_moves(code: LearnedCode) -> tuple[int, int, int]:
    """``(words used, moves meant, the closest Hamming distance between two used words that
    mean different moves)``."""
    used = torch.unique(code.words)
    bits = code.symbols[used] < 0  # [W, M]
    d = (bits[:, None, :] != bits[None, :, :]).sum(-1)  # [W, W]
    moves = code.meaning[used]
    differ = moves[:, None] != moves[None, :]
    closest = int(d[differ].min()) if bool(differ.any()) else 0
    return len(used), len(torch.unique(moves)), closest


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", type=Path, help="rowN folders of trained BINARY members")
    p.add_argument("--noiseless", type=Path, help="the noiseless DQN's run folder (optional)")
    p.add_argument("--episodes", type=int, default=10_000)
    p.add_argument("--seed", type=int, default=123)
    a = p.parse_args()
    dqn = None
    if a.noiseless is not None:
        dqn = load_trained(a.noiseless).agent.policy
    for folder in a.runs:
        run = load_trained(folder).agent
        spec = run.config.channels[0]
        code = code_of(run)
        soft = spec.kind != "bsc"  # over a BSC, ML decoding of Hamming(7,4) is the syndrome's
        ml = "soft" if soft else "hard (ML over a BSC)"
        teams = {
            "learned": run.act,
            "learned code, correlation decoder": CorrelationDecoder(run, code),
            f"learned moves, Hamming(7,4) {ml}": HammingSeparation(
                learned_policy(code, run.config.L), hc_mapping(), soft=soft),
        }  # fmt: skip
        if dqn is not None:
            name = "HAMMING (HC, SOFT)" if soft else "HAMMING (HC)"
            teams[name] = HammingSeparation(dqn, hc_mapping(), soft=soft)
        used, moves, closest = min_distance_between_moves(code)
        print(f"{folder}: {spec}; {used} words used, meaning {moves} moves; closest two words "
              f"of different moves at Hamming distance {closest}")  # fmt: skip
        for name, act in teams.items():
            est = episode_lengths(run.make_env(a.episodes, seed=a.seed), act).mean
            print(f"  {name:50s} {est.value:.3f} ± {est.ci95:.3f}")


if __name__ == "__main__":
    main()

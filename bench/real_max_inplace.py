"""In-place ReLUs when the REAL (MAX TARGET) guide values its candidate words
(``EnsembleMLP.tail(inplace=True)``) against the allocating ones, in the same run: the wall
time of training the recipe for ``--env-steps`` (AWGN 6 dB, one member, one thread),
alternating the two ``--repeats`` times, and whether the trained networks are bit for bit the
same (they must be: the change reuses memory, not arithmetic).

    OMP_NUM_THREADS=1 .venv/bin/python bench/real_max_inplace.py
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import torch

from effcomm.agents.nets import EnsembleMLP
from effcomm.channels import ChannelSpec
from effcomm.train import guided_robot as gr


def _allocating_tail(self, z, start, inplace=False):
    """The tail before the change: a fresh tensor for every ReLU."""
    shape = z.shape
    z = z.reshape(shape[0], -1, shape[-1])
    for i in range(start, len(self.weights)):
        z = torch.baddbmm(self.biases[i], torch.relu(z), self.weights[i])
    return z.view(*shape[:-1], z.shape[-1])


def _train(env_steps: int) -> tuple[float, torch.Tensor]:
    cfg = gr.default_joint_config("default", channels=(ChannelSpec("awgn", snr_db=6.0),),
                                  guide="real", env_steps=env_steps, seed=0,
                                  scout_recipe="hamming")  # fmt: skip
    cfg = replace(cfg, guide_ddpg=replace(cfg.guide_ddpg, **gr.REAL_RECIPES["max-target"]))
    start = time.perf_counter()
    team = gr.train_joint(cfg)
    seconds = time.perf_counter() - start
    params = [*team.guide.parameters(), *team.scout.parameters()]
    return seconds, torch.cat([p.detach().flatten() for p in params])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-steps", type=int, default=150_000, help="per run (default 150K)")
    parser.add_argument("--repeats", type=int, default=2, help="runs of each (default 2)")
    args = parser.parse_args()
    if args.env_steps < 10_000 or args.repeats < 1:
        parser.error("--env-steps must be >= 10000 and --repeats >= 1")
    torch.set_num_threads(1)
    in_place = EnsembleMLP.tail
    times: dict[str, list[float]] = {"allocating": [], "in place": []}
    weights: dict[str, torch.Tensor] = {}
    for _ in range(args.repeats):
        for name, tail in (("allocating", _allocating_tail), ("in place", in_place)):
            EnsembleMLP.tail = tail
            seconds, weights[name] = _train(args.env_steps)
            times[name].append(seconds)
            print(f"{name:>10s} {seconds:7.1f} s", flush=True)
    EnsembleMLP.tail = in_place
    best = {k: min(v) for k, v in times.items()}
    same = torch.equal(weights["allocating"], weights["in place"])
    print(f"best of {args.repeats}: allocating {best['allocating']:.1f} s, in place "
          f"{best['in place']:.1f} s, ratio {best['allocating'] / best['in place']:.2f}; "
          f"trained networks identical: {same}")  # fmt: skip


if __name__ == "__main__":
    main()

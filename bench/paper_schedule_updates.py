"""Update steps of the `paper` schedule in an ensemble: the noiseless DQN's 7 members (deltas
0, 0, 0.05, 0.05, 0.1, 0.1, 0.2), 300 episodes each, one thread. Under per-member credit an
update step is taken whenever some member finished an episode; before it, once per mean
finished episode. Run it at two commits to compare (docs/design.md, "Guided-robot learning"):

    PYTHONPATH=src OMP_NUM_THREADS=1 .venv/bin/python bench/paper_schedule_updates.py
"""

from __future__ import annotations

import time

import torch

from effcomm.train.guided_robot import default_noiseless_config, train_noiseless_dqn


def main() -> None:
    torch.set_num_threads(1)
    deltas = (0.0, 0.0, 0.05, 0.05, 0.1, 0.1, 0.2)
    cfg = default_noiseless_config("paper", deltas=deltas, episodes=300, history_every=100)
    t = time.perf_counter()
    tr = train_noiseless_dqn(cfg)
    print(f"K=7, 300 episodes each: {tr.updates} update steps, {tr.env_steps} vector steps, "
          f"{time.perf_counter() - t:.0f}s")  # fmt: skip


if __name__ == "__main__":
    main()

"""The cost of valuing candidate words under the REAL guide's critic: ``DDPG.values_of_words``
(the observation's share of the first layer once per observation) against ``DDPG.value`` on
every (observation, word) pair, in the same run; one ensemble of 9 members, a batch of 256
observations of the 8x8 grid and 16 words each, as in a ``default`` update with ``candidates=16``.

    OMP_NUM_THREADS=1 .venv/bin/python bench/candidate_values.py
"""

from __future__ import annotations

import time

import torch

from effcomm.agents.ddpg import DDPG, DDPGConfig


def _seconds(fn, repeats: int) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - start) / repeats


def main() -> None:
    torch.set_num_threads(1)
    K, B, n, M, obs_dim = 9, 256, 16, 7, 128
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(K, B, obs_dim, generator=gen)
    words = torch.randn(K, B, n, M, generator=gen)
    print(f"{'critic':>10s} {'pairs ms':>9s} {'shared ms':>9s} {'ratio':>6s}")
    for hidden in ((64, 64), (128, 128), (256, 256)):
        ddpg = DDPG(obs_dim, M, DDPGConfig(critic_hidden=hidden), num_models=K, generator=gen)
        with torch.no_grad():
            o = obs.unsqueeze(2).expand(-1, -1, n, -1).reshape(K, B * n, obs_dim)
            w = words.reshape(K, B * n, M)
            pairs = _seconds(lambda: ddpg.value(o, w), 20)  # noqa: B023
            shared = _seconds(lambda: ddpg.values_of_words(obs, words), 20)  # noqa: B023
        label = "-".join(map(str, hidden))
        print(f"{label:>10s} {pairs * 1e3:9.2f} {shared * 1e3:9.2f} {pairs / shared:6.2f}")


if __name__ == "__main__":
    main()

"""Cost of the Q update's ``Q(o, a)`` term: the whole output layer then a gather, against
:meth:`EnsembleMLP.forward_at` (the last layer at the taken action only), in the same run
(best of 50 calls each).

One CPU thread, 9 members (an SNR sweep's ensemble), batch 256, the paper's 64-64 hidden layers,
input 2L^2 = 128, outputs 128 (BINARY guide, M = 7) and 1024 (M = 10); forward and backward.

    OMP_NUM_THREADS=1 .venv/bin/python bench/bench_qnet.py
"""

from __future__ import annotations

import torch

from _timing import best_time
from effcomm.agents.nets import EnsembleMLP


def main() -> None:
    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(0)
    print(f"{'outputs':>8s} {'full+gather (ms)':>17s} {'forward_at (ms)':>16s} {'ratio':>6s}")
    for outputs in (128, 1024):
        net = EnsembleMLP(9, 128, outputs, init_std=None, generator=gen)
        x = torch.randn(9, 256, 128, generator=gen)
        index = torch.randint(0, outputs, (9, 256), generator=gen)

        def full(net=net, x=x, index=index) -> None:
            net.zero_grad(set_to_none=True)
            net(x).gather(-1, index.unsqueeze(-1)).square().sum().backward()

        def at(net=net, x=x, index=index) -> None:
            net.zero_grad(set_to_none=True)
            net.forward_at(x, index).square().sum().backward()

        t_full, t_at = best_time(full, repeats=50), best_time(at, repeats=50)
        print(f"{outputs:8d} {1e3 * t_full:17.2f} {1e3 * t_at:16.2f} {t_full / t_at:6.1f}")


if __name__ == "__main__":
    main()

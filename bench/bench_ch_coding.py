"""Learned channel code vs Hamming(7,4): encode + decode latency and throughput, and training
time to BLER 1e-2 at 5 dB per method.

    python bench/bench_ch_coding.py [--batch 1000000] [--repeats 20] [--train] [--threads 1]

Latency: one message, ``decode(modulate(m))`` with no channel (the per-message cost of the code
itself). Throughput: the same on a batch. The baseline in the same run is BPSK Hamming(7,4) with
syndrome decoding of hard decisions (``Hamming74.modulate`` / ``decode_hard_symbols``). The
learned pair is an A2C code trained briefly (its speed does not depend on how well it is trained).
With ``--train``, each method trains on AWGN at 5 dB (batches of 2,000 episodes) until the
convergence history (5e4 blocks, every 1e5 episodes) shows BLER <= 1e-2, or 1.2e7 episodes.
"""

from __future__ import annotations

import argparse
import platform
import time

import torch

from _timing import best_time
from effcomm.codes import Hamming74
from effcomm.train import train_channel_code


def _latency(fn, repeats: int, inner: int = 2000) -> float:
    """Best over ``repeats`` of the mean time of ``inner`` calls, in seconds."""
    return best_time(lambda: [fn() for _ in range(inner)], repeats) / inner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--train", action="store_true", help="also time training to BLER 1e-2")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    code = train_channel_code("a2c", 5.0, episodes=200_000, batch_size=1_000, eval_snr_db=None)
    ham = Hamming74()
    gen = torch.Generator().manual_seed(0)
    m1 = torch.randint(16, (1,), generator=gen)
    mb = torch.randint(16, (args.batch,), generator=gen)

    def learned(m):
        return code.decode(code.modulate(m))

    def hamming(m):
        return ham.decode_hard_symbols(ham.modulate(m))

    assert torch.equal(hamming(mb), mb) and torch.equal(learned(mb[:1000]), learned(mb[:1000]))
    print(
        f"# {platform.processor() or platform.machine()}, torch {torch.__version__}, "
        f"threads {torch.get_num_threads()}"
    )
    rows = []
    with torch.inference_mode():
        for name, fn in (("learned (A2C) pair", learned), ("Hamming(7,4) syndrome", hamming)):
            lat = _latency(lambda fn=fn: fn(m1), args.repeats)
            thr = args.batch / best_time(lambda fn=fn: fn(mb), args.repeats)
            rows.append((name, lat, thr))
            print(
                f"{name:24s} latency {lat * 1e6:7.2f} us/message   "
                f"throughput {thr / 1e6:7.2f} M messages/s"
            )
    (_, lat_l, thr_l), (_, lat_h, thr_h) = rows
    print(f"ratio learned/Hamming: latency {lat_l / lat_h:.2f}x, throughput {thr_l / thr_h:.2f}x")
    print(
        f"targets: latency <= 30 us each: {lat_l <= 30e-6 and lat_h <= 30e-6}; "
        f"learned throughput >= 1e6/s: {thr_l >= 1e6}"
    )

    if args.train:
        print("\n# training time to BLER <= 1e-2 at 5 dB (AWGN, trained at 5 dB)")
        for method in ("ae", "a2c", "reinforce", "ddpg"):
            t0 = time.perf_counter()
            c = train_channel_code(
                method,
                5.0,
                episodes=12_000_000,
                batch_size=2_000,
                eval_every=100_000,
                eval_blocks=50_000,
                target_bler=1e-2,
                seed=0,
            )
            wall = time.perf_counter() - t0
            final = c.history[-1][1]
            hit = final <= 1e-2
            print(
                f"{method:10s} {'reached' if hit else 'NOT reached'} at {c.episodes:>10,d} "
                f"episodes: train {c.wall_time_s:6.1f} s (wall with evaluations {wall:6.1f} s), "
                f"BLER {final:.4f}"
            )


if __name__ == "__main__":
    main()

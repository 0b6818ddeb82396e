"""Hamming(7,4) encode + decode throughput (batched) and latency (one message).

    python bench/bench_hamming.py [--batch 1000000] [--repeats 20]

Encode: message integers -> codeword bits (table gather). Decode: received bits -> message by
syndrome decoding (128-entry table). The baseline in the same run is the textbook matrix form:
``c = d G mod 2``, ``s = H r mod 2``, compare s with the columns of H, flip, take the data bits.
"""

from __future__ import annotations

import argparse
import platform

import torch

from _timing import best_time
from effcomm.codes import Hamming74, int_to_bits


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()

    code = Hamming74(args.device)
    gen = torch.Generator(device=args.device).manual_seed(0)
    m = torch.randint(16, (args.batch,), generator=gen, device=args.device)
    errors = torch.zeros(args.batch, 7, dtype=torch.long, device=args.device)
    errors[torch.arange(args.batch), torch.randint(7, (args.batch,), generator=gen)] = 1

    def table_chain(msgs, err):
        return code.decode_hard(code.encode(msgs) ^ err)

    def matrix_chain(msgs, err):
        word = code.encode_bits(int_to_bits(msgs, 4)) ^ err
        return code._syndrome_decode(word)

    assert torch.equal(table_chain(m, errors), m) and torch.equal(matrix_chain(m, errors), m)

    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)
    one_m, one_e = m[:1].clone(), errors[:1].clone()
    rows = []
    for name, chain in (("table (library)", table_chain), ("matrix (baseline)", matrix_chain)):
        t = best_time(lambda c=chain: (c(m, errors), sync()), args.repeats)
        lat = best_time(lambda c=chain: (c(one_m, one_e), sync()), args.repeats * 50)
        rows.append((name, args.batch / t, lat * 1e6))

    print(
        f"Hamming(7,4) encode+decode, batch {args.batch:,}, device {args.device}, "
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, {platform.machine()}"
    )
    print(f"{'implementation':<20}{'messages/s':>16}{'latency of 1 msg (us)':>26}")
    for name, rate, lat in rows:
        print(f"{name:<20}{rate:>16,.0f}{lat:>26.1f}")
    print(f"speed-up of the table decoder over the matrix baseline: {rows[0][1] / rows[1][1]:.1f}x")
    print("targets: >= 5,000,000 messages/s batched, <= 30 us per message")


if __name__ == "__main__":
    main()

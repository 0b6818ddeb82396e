"""The channel-coding figures' learned columns at one fidelity, with baselines, bounds and gains.

    python bench/run_ch_coding_default.py [--fidelity default] [--out /tmp/cc_results]
        [--figures awgn bn01 bn02 conv] [--seed 0]

One model per learned column and channel, trained over the figure's SNR grid 0..5 dB (one SNR
per step, cycled), evaluated at every SNR by Monte Carlo until 200 block errors or 1e7 blocks.
The convergence figure trains each method at 5 dB. Writes, under --out: ch_coding_awgn.csv,
ch_coding_bn01.csv, ch_coding_bn02.csv (paper columns, then ours, then *_CI95), conv_ch_code.csv,
gains.csv, codebooks.csv, timings.csv and models/*.pt. One process, torch threads 1.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
import zlib
from pathlib import Path

import torch

from effcomm.baselines import hamming_bler, simulate_bler
from effcomm.baselines.bounds import normal_approx_bler, snr_at_bler, snr_gain_db, sp59_bler
from effcomm.channels import AWGN, BurstNoise
from effcomm.train import COLUMNS, hamming_codebook_summary, train_channel_code

SNRS = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
METHODS = ["ddpg", "reinforce", "a2c", "ae"]
FIGURES = {
    "awgn": ("ch_coding_awgn.csv", None),
    "bn01": ("ch_coding_bn01.csv", 0.1),
    "bn02": ("ch_coding_bn02.csv", 0.2),
}


def factory(p_b):
    if p_b is None:
        return AWGN
    return lambda s: BurstNoise.from_expected_snr(s, p_b, 2.0)


def gen_for(*parts) -> torch.Generator:
    return torch.Generator().manual_seed(zlib.crc32(repr(parts).encode()))


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in r])


def run_figure(name, args, out, gains, books, timings):
    csv_name, p_b = FIGURES[name]
    make = factory(p_b)
    cols: dict[str, list] = {}
    for method in METHODS:
        t0 = time.perf_counter()
        code = train_channel_code(
            method,
            tuple(SNRS),
            channel_factory=make,
            fidelity=args.fidelity,
            seed=args.seed,
            eval_snr_db=5.0,
        )
        t_train = time.perf_counter() - t0
        torch.save(code.state_dict(), out / "models" / f"{name}_{method}.pt")
        est = []
        for s in SNRS:
            g = gen_for(args.seed, csv_name, s)
            est.append(
                simulate_bler(code.modulate, code.decode, make(s), 16, 200, 10**7, generator=g)
            )
        cols[COLUMNS[method]] = est
        books.append([name, COLUMNS[method], *code.summary().values()])
        timings.append(
            [
                name,
                COLUMNS[method],
                code.episodes,
                round(code.wall_time_s, 1),
                round(t_train, 1),
                round(time.perf_counter() - t0, 1),
            ]
        )
        print(
            name,
            method,
            f"train {code.wall_time_s:.0f}s",
            [f"{e.value:.4g}" for e in est],
            flush=True,
        )
    for label, soft in (("HAMMING", False), ("HAMMING (SOFT)", True)):
        cols[label] = [
            hamming_bler(
                make(s),
                soft=soft,
                max_errors=200,
                max_blocks=10**7,
                generator=gen_for(args.seed, csv_name, s),
            )
            for s in SNRS
        ]
    order = ["HAMMING", "DDPG", "REINFORCE", "A2C", "AE (KNOWN CHANNEL)", "HAMMING (SOFT)"]
    header = ["SNR", *order]
    values = {k: [e.value for e in v] for k, v in cols.items()}
    if p_b is None:
        values["SP59"] = [sp59_bler(s) for s in SNRS]
        values["NORMAL APPROX"] = [normal_approx_bler(s) for s in SNRS]
        header += ["SP59", "NORMAL APPROX"]
    header += [f"{c}_CI95" for c in order]
    rows = []
    for i, s in enumerate(SNRS):
        row = [s] + [values[c][i] for c in header[1:] if not c.endswith("_CI95")]
        row += [cols[c][i].ci95 for c in order]
        rows.append(row)
    write_csv(out / csv_name, header, rows)
    refs = ["HAMMING", "HAMMING (SOFT)", "AE (KNOWN CHANNEL)"] + (["SP59"] if p_b is None else [])
    for col in ["DDPG", "REINFORCE", "A2C", "AE (KNOWN CHANNEL)", "HAMMING (SOFT)"]:
        rec = [name, col]
        for ref in refs:
            try:
                rec.append(snr_gain_db(SNRS, values[col], SNRS, values[ref]))
            except ValueError:
                rec.append(math.nan)
        rec.append(snr_at_bler(SNRS, values[col], 1e-2))
        gains.append((rec, refs))


def run_convergence(args, out, timings):
    hist = {}
    for method in METHODS:
        t0 = time.perf_counter()
        code = train_channel_code(method, 5.0, fidelity=args.fidelity, seed=args.seed)
        hist[COLUMNS[method]] = dict(code.history)
        timings.append(
            [
                "conv",
                COLUMNS[method],
                code.episodes,
                round(code.wall_time_s, 1),
                round(time.perf_counter() - t0, 1),
                "",
            ]
        )
        print("conv", method, f"final {code.history[-1]}", flush=True)
    steps = sorted(set().union(*[h.keys() for h in hist.values()]))
    header = ["Step", "DDPG", "REINFORCE", "A2C", "AE (KNOWN CHANNEL)"]
    write_csv(
        out / "conv_ch_code.csv",
        header,
        [[s] + [hist[c].get(s, "") for c in header[1:]] for s in steps],
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fidelity", default="default")
    ap.add_argument("--out", default="/tmp/cc_results")
    ap.add_argument("--figures", nargs="+", default=["awgn", "bn01", "bn02", "conv"])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    (out / "models").mkdir(parents=True, exist_ok=True)
    gains, books, timings = [], [["figure", "HAMMING", *hamming_codebook_summary().values()]], []
    books[0] = ["reference", "HAMMING", *hamming_codebook_summary().values()]
    for name in args.figures:
        t0 = time.perf_counter()
        if name == "conv":
            run_convergence(args, out, timings)
        else:
            run_figure(name, args, out, gains, books, timings)
        print(f"== {name}: {time.perf_counter() - t0:.0f} s", flush=True)
        timings.append([name, "ALL", "", "", round(time.perf_counter() - t0, 1), ""])
        rows = []
        for rec, refs in gains:
            rows.append(
                rec[:2]
                + [f"{r}={v:.3f}" for r, v in zip(refs, rec[2:], strict=False)]
                + [f"snr@1e-2={rec[-1]:.3f}"]
            )
        with (out / "gains.csv").open("w") as f:
            f.write("figure,column,gains in dB over (positive = column better),...\n")
            for r in rows:
                f.write(",".join(str(x) for x in r) + "\n")
        write_csv(
            out / "codebooks.csv", ["figure", "column", "min_distance", "mean_distance"], books
        )
        write_csv(
            out / "timings.csv",
            ["figure", "column", "episodes", "train_s", "train_plus_history_s", "total_s"],
            timings,
        )


if __name__ == "__main__":
    main()

"""``effcomm codebook RUN_DIR``: the code a channel-coding run learned and its distance profile
(:mod:`effcomm.codes.distance`), beside BPSK Hamming(7,4)'s."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from torch import Tensor

from effcomm.checks import check_snr_db
from effcomm.codes import Hamming74, distance_histogram, distance_profile, union_bound_bler
from effcomm.io import atomic_write
from effcomm.runs import RunError, load_run

__all__ = ["UNION_BOUND_SNR_DB", "codebook_report", "profile_lines"]


#: the SNR of the union bound in the report: about where soft-ML Hamming(7,4) reaches BLER 1e-2.
UNION_BOUND_SNR_DB = 4.7


def profile_lines(
    books: list[tuple[str, Tensor]], rtol: float = 0.02, snr_db: float = UNION_BOUND_SNR_DB
) -> list[str]:
    """The distance profiles of ``books`` (``[(name, [K, M] codebook)]``) side by side: minimum
    and mean distance, nearest pairs and neighbours (within ``rtol`` of ``d_min``), each
    codeword's nearest-neighbour distance, the AWGN union bound at ``snr_db`` and the histogram
    of the pairwise distances (bins of 0.25).

    Raises:
        ValueError: a bad codebook, ``rtol`` or ``snr_db`` (the message names it).
    """
    check_snr_db(snr_db)
    profiles = [(name, distance_profile(book, rtol), book) for name, book in books]
    w = max(14, *(len(n) + 2 for n, _, _ in profiles))

    def row(label: str, values: list[str]) -> str:
        return (f"{label:<62}" + "".join(f"{v:>{w}}" for v in values)).rstrip()

    pct = f"{100 * rtol:g}%"
    lines = [row("distance profile (Euclidean)", [n for n, _, _ in profiles])]
    lines.append(row("minimum distance d_min", [f"{p.min_distance:.3f}" for _, p, _ in profiles]))
    lines.append(row("mean pairwise distance", [f"{p.mean_distance:.3f}" for _, p, _ in profiles]))
    lines.append(row(f"pairs within {pct} of d_min", [str(p.min_pairs) for _, p, _ in profiles]))
    lines.append(
        row(
            f"nearest neighbours per codeword (within {pct}): mean / max",
            [f"{p.nearest_neighbours:.2f} / {p.max_nearest_neighbours}" for _, p, _ in profiles],
        )
    )
    lines.append(
        row(
            "nearest-neighbour distance per codeword: min / median / max",
            [
                "/".join(f"{float(v):.2f}" for v in (nd.min(), nd.median(), nd.max()))
                for nd in (p.nearest_distance for _, p, _ in profiles)
            ],
        )
    )
    lines.append(
        row(
            f"AWGN union bound on the ML BLER at {snr_db:g} dB",
            [f"{union_bound_bler(b, snr_db):.4g}" for _, _, b in profiles],
        )
    )
    hists = [distance_histogram(p.distances) for _, p, _ in profiles]
    n_pairs = [p.distances.numel() for _, p, _ in profiles]
    lines.append(row(f"pairwise distances ({'/'.join(map(str, set(n_pairs)))} pairs), by bin", []))
    for left in sorted(set().union(*hists)):
        lines.append(
            row(f"  [{left:.2f}, {left + 0.25:.2f})", [str(h.get(left, 0)) for h in hists])
        )
    return lines


def codebook_report(
    run_dir: str | Path, rtol: float = 0.02, snr_db: float = UNION_BOUND_SNR_DB
) -> tuple[str, Path]:
    """Text report and a PNG (``RUN_DIR/codebook.png``) of a run's learned codebook: its
    codewords, then its distance profile beside BPSK Hamming(7,4)'s (:func:`profile_lines`).

    Raises:
        RunError: the folder is not a finished channel-coding run.
        ValueError: ``rtol`` or ``snr_db`` out of range.
    """
    from effcomm.train.channel_coding import TrainedCode

    check_snr_db(snr_db)
    if not (isinstance(rtol, int | float) and 0.0 <= rtol < 1.0):
        raise ValueError(f"rtol must be in [0, 1), got {rtol!r}")
    run_dir = Path(run_dir)
    config, state, _ = load_run(run_dir)
    if config.get("problem") != "channel_coding":
        raise RunError(f"{run_dir} is not a channel-coding run (problem={config.get('problem')!r})")
    code = TrainedCode.from_state_dict(state)
    cb = code.codebook()  # [16, 7]
    hamming = Hamming74().symbols  # [16, 7]
    lines = [f"{config['column']} ({config['csv']}, trained at SNR {config['train_snr_db']} dB)"]
    lines.append("message  codeword (power-normalised, ||x||^2 = 7)")
    for m, row in enumerate(cb.tolist()):
        lines.append(f"{m:>7}  " + " ".join(f"{v:+.3f}" for v in row))
    lines.append("")
    lines += profile_lines([(config["column"], cb), ("Hamming(7,4) BPSK", hamming)], rtol, snr_db)

    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2), sharey=True)
    for ax, (title, book) in zip(
        axes, ((config["column"], cb), ("Hamming(7,4) BPSK", hamming)), strict=True
    ):
        im = ax.imshow(book.numpy(), cmap="RdBu", vmin=-2.5, vmax=2.5, aspect="auto")
        ax.set_title(title)
        ax.set_xlabel("channel use")
        ax.set_xticks(range(book.shape[1]))
    axes[0].set_ylabel("message")
    axes[0].set_yticks(range(16))
    fig.colorbar(im, ax=axes, shrink=0.8, label="channel input")
    path = run_dir / "codebook.png"
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    finally:
        plt.close(fig)
    return "\n".join(lines), path

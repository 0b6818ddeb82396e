"""``effcomm codebook RUN_DIR``: the code a channel-coding run learned, beside Hamming(7,4)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from effcomm.codes import Hamming74
from effcomm.io import atomic_write
from effcomm.runs import RunError, load_run

__all__ = ["codebook_report"]


def codebook_report(run_dir: str | Path) -> tuple[str, Path]:
    """Text report and a PNG (``RUN_DIR/codebook.png``) of a run's learned codebook.

    Raises:
        RunError: the folder is not a finished channel-coding run.
    """
    from effcomm.train.channel_coding import (
        TrainedCode,
        codebook_summary,
        hamming_codebook_summary,
    )

    run_dir = Path(run_dir)
    config, state, _ = load_run(run_dir)
    if config.get("problem") != "channel_coding":
        raise RunError(f"{run_dir} is not a channel-coding run (problem={config.get('problem')!r})")
    code = TrainedCode.from_state_dict(state)
    cb = code.codebook()  # [16, 7]
    learned, hamming = codebook_summary(cb), hamming_codebook_summary()
    lines = [f"{config['column']} ({config['csv']}, trained at SNR {config['train_snr_db']} dB)"]
    lines.append("message  codeword (power-normalised, ||x||^2 = 7)")
    for m, row in enumerate(cb.tolist()):
        lines.append(f"{m:>7}  " + " ".join(f"{v:+.3f}" for v in row))
    lines.append(f"{'':<22}{'min distance':>14}{'mean distance':>15}")
    for name, s in ((config["column"], learned), ("Hamming(7,4) BPSK", hamming)):
        lines.append(f"{name:<22}{s['min_distance']:>14.3f}{s['mean_distance']:>15.3f}")

    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2), sharey=True)
    for ax, (title, book) in zip(
        axes, ((config["column"], cb), ("Hamming(7,4) BPSK", Hamming74().symbols)), strict=True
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

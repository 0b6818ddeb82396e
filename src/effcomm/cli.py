"""The ``effcomm`` command line: ``effcomm list`` and ``effcomm reproduce FIGURE``.

Bad input exits with status 2 and one line on stderr, without a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line, then exits with status 2."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def _build_parser() -> argparse.ArgumentParser:
    from effcomm.experiments.registry import FIDELITIES

    parser = _Parser(prog="effcomm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sub.add_parser("list", help="the figures, their CSV files and columns, and what is available")

    rep = sub.add_parser("reproduce", help="write a figure's CSVs (OUT/Data) and PNG (OUT/figures)")
    rep.add_argument("figure", help="the paper's figure label, e.g. bsc_grid_world (see `list`)")
    rep.add_argument("--columns", help='comma-separated columns, e.g. "OPT (HC),LB"')
    rep.add_argument("--fidelity", default="quick", help=f"one of {', '.join(FIDELITIES)}")
    rep.add_argument("--out", default="results", help="output folder (default: results)")
    rep.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    rep.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    rep.add_argument("--device", default="cpu", help="cpu or cuda")
    rep.add_argument(
        "--threads",
        type=int,
        default=None,
        help="torch threads of this process (default: torch's; workers of --jobs use 1)",
    )
    rep.add_argument("--no-progress", action="store_true", help="hide the progress bar")

    ev = sub.add_parser("eval", help="re-evaluate a guided-robot run folder (greedy policies)")
    ev.add_argument("run_dir", help="e.g. results/runs/bsc_grid_world/binary/quick-s0/row2")
    ev.add_argument("--episodes", type=int, default=10_000, help="fresh episodes (default 10K)")
    ev.add_argument("--seed", type=int, default=12345, help="evaluation seed")

    pl = sub.add_parser("play", help="show episodes of a guided-robot run: grid, path, codewords")
    pl.add_argument("run_dir", help="a guided-robot run folder")
    pl.add_argument("--episodes", type=int, default=3, help="episodes to show (default 3)")
    pl.add_argument("--seed", type=int, default=0, help="seed of the episodes")

    cb = sub.add_parser("codebook", help="print and plot the code a channel-coding run learned")
    cb.add_argument("run_dir", help="a run folder, e.g. results/runs/ch_coding_awgn/a2c/quick-s0")
    return parser


def _cmd_list() -> int:
    from effcomm.experiments.registry import REGISTRY

    for fig in REGISTRY.values():
        print(f"{fig.name}: {fig.caption}")
        if fig.needs:
            print(f"  (figure only) needs {fig.needs}")
        for csv in fig.csvs:
            print(f"  Data/{csv.file}  x = {csv.x}")
            for col in csv.columns:
                state = "available" if col.available else f"needs {col.needs}"
                tag = " [extra]" if col.extra else ""
                print(f"    {col.name:<22}{tag:<8} {state}")
    return 0


def _check_device(device: str) -> str:
    from effcomm.experiments.reproduce import UsageError

    if device not in ("cpu", "cuda") and not device.startswith("cuda:"):
        raise UsageError(f"--device must be cpu or cuda, got {device!r}")
    if device.startswith("cuda"):
        import torch

        if not torch.cuda.is_available():
            raise UsageError(
                "--device cuda: no CUDA device is available (torch.cuda.is_available())"
            )
    return device


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from effcomm.experiments.reproduce import check_writable, reproduce

    columns = None
    if args.columns is not None:
        columns = [c.strip() for c in args.columns.split(",") if c.strip()]
    _check_device(args.device)
    from effcomm.experiments.registry import FIDELITIES
    from effcomm.experiments.reproduce import UsageError, figure_spec, select_columns

    # Validate everything before touching --out.
    select_columns(figure_spec(args.figure), columns)
    if args.fidelity not in FIDELITIES:
        raise UsageError(f"unknown fidelity {args.fidelity!r}; valid: {', '.join(FIDELITIES)}")
    if args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.threads is not None:
        if args.threads < 1:
            raise UsageError(f"--threads must be >= 1, got {args.threads}")
        import torch

        torch.set_num_threads(args.threads)
    out = check_writable(args.out)
    result = reproduce(
        args.figure,
        out,
        fidelity=args.fidelity,
        columns=columns,
        seed=args.seed,
        jobs=args.jobs,
        device=args.device,
        progress=not args.no_progress,
    )
    for note in result.notes:
        print(f"note: {note}")
    if result.skipped:
        names = ", ".join(c.name for c in result.skipped)
        print(f"skipped (not implemented yet): {names}")
    if result.gains:
        print("average SNR gains (dB): over HAMMING | gap to SP59 | gap to AE (KNOWN CHANNEL)")
        for file, col, g, sp, ae in result.gains:
            print(f"  {file:<22} {col:<20} {g:+7.2f} | {sp:+7.2f} | {ae:+7.2f}")
    for p in result.csv_paths:
        print(f"CSV: {p}")
    if result.gains_path:
        print(f"CSV: {result.gains_path}")
    print(f"PNG: {result.png_path}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from effcomm.experiments.reproduce import UsageError
    from effcomm.runs import RunError, is_finished

    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if not is_finished(args.run_dir):
        raise RunError(f"{args.run_dir} is not a finished run folder (no readable result.json)")
    from effcomm.train.checkpoint import evaluate_run, play_run

    try:
        if args.command == "play":
            print(play_run(args.run_dir, episodes=args.episodes, seed=args.seed))
            return 0
        stats = evaluate_run(args.run_dir, episodes=args.episodes, seed=args.seed)
    except (KeyError, ValueError, RuntimeError) as e:
        raise RunError(f"{args.run_dir} is not a guided-robot run ({e})") from None
    m = stats.mean
    print(f"{args.run_dir}: {m.value:.4f} +- {m.ci95:.4f} steps (95% CI) over {m.n} episodes, "
          f"{stats.truncated} hit t_max")  # fmt: skip
    return 0


def _cmd_codebook(args: argparse.Namespace) -> int:
    from effcomm.experiments.codebook import codebook_report

    text, png = codebook_report(args.run_dir)
    print(text)
    print(f"PNG: {png}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``effcomm`` console script."""
    from effcomm.experiments.reproduce import UsageError
    from effcomm.runs import RunError

    args = _build_parser().parse_args(argv)
    try:
        if args.command == "list":
            return _cmd_list()
        if args.command == "codebook":
            return _cmd_codebook(args)
        if args.command in ("eval", "play"):
            return _cmd_run(args)
        return _cmd_reproduce(args)
    except (UsageError, RunError) as e:
        print(f"effcomm: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "effcomm: interrupted; finished files are complete, the rest were not written",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":
    sys.exit(main())

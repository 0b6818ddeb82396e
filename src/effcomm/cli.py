"""The ``effcomm`` command line: ``list``, ``reproduce FIGURE|all``, ``status OUT``, ``report OUT``,
``train``, ``eval RUN``, ``plot RUN...``.

Bad input exits with status 2 and one line on stderr, without a traceback; a sweep in which some
points failed exits with status 1 after writing the others; Ctrl-C exits with status 130, and
SIGTERM (``kill PID``) stops a run the same way with status 143.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
from collections.abc import Iterator, Sequence

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line, then exits with status 2."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def _build_parser() -> argparse.ArgumentParser:
    from effcomm.fidelity import FIDELITIES

    parser = _Parser(prog="effcomm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sub.add_parser("list", help="the figures, their CSV files and columns, and what is available")

    rep = sub.add_parser("reproduce", help="write a figure's CSVs (OUT/Data) and PNG (OUT/figures)")
    rep.add_argument(
        "figure", help="the paper's figure label, e.g. bsc_grid_world (see `list`), or all"
    )
    rep.add_argument(
        "--columns",
        help='comma-separated columns, e.g. "OPT (HC),LB" (a comma '
        "inside a name's parentheses does not split)",
    )
    rep.add_argument(
        "--csv", help="comma-separated CSV files (panels) of the figure, e.g. awgn_grid_world.csv"
    )
    rep.add_argument(
        "--rows",
        help="comma-separated x values (p_e, or SNR in dB) of the rows to compute, e.g. 6,9; "
        "the other rows keep the points already finished in --out",
    )
    rep.add_argument("--fidelity", default="quick", help=f"one of {', '.join(FIDELITIES)}")
    rep.add_argument("--out", default="results", help="output folder (default: results)")
    rep.add_argument("--seed", type=int, default=0, help="base seed, 0..2**31-1 (default 0)")
    rep.add_argument(
        "--jobs", type=int, default=1, help="worker processes, at most one per task (default 1)"
    )
    rep.add_argument("--device", default="cpu", help="cpu or cuda")
    rep.add_argument(
        "--threads",
        type=int,
        default=None,
        help="torch threads of this process outside its tasks (default: torch's); every task "
        "computes with one thread, so the same seed gives the same CSV whatever --jobs, "
        "--threads or --backend",
    )
    rep.add_argument(
        "--seeds",
        type=int,
        default=1,
        help="seeds per point: the CSV holds their mean and a t-interval (default 1)",
    )
    rep.add_argument("--backend", default="local", help="local (default) or ray")
    rep.add_argument(
        "--address",
        default=None,
        help="Ray cluster address, e.g. auto or ray://head:10001 (--backend ray)",
    )
    rep.add_argument("--no-progress", action="store_true", help="hide the progress bar")

    st = sub.add_parser("status", help="done, running, failed and missing points of a sweep")
    st.add_argument("out", help="the sweep's output folder (its --out)")
    st.add_argument("--verbose", "-v", action="store_true", help="list every unfinished point")

    rp = sub.add_parser("report", help="write OUT/REPORT.md: figures and the paper's claims")
    rp.add_argument("out", help="the output folder of a reproduction")
    rp.add_argument(
        "--time",
        action="store_true",
        help="first time encode-decode of OUT's A2C code and of Hamming(7,4) "
        "(writes OUT/bench/encode_decode.json)",
    )

    ev = sub.add_parser(
        "eval", help="re-evaluate a guided-robot or `effcomm train` run folder (greedy policies)"
    )
    ev.add_argument(
        "run_dir",
        help="e.g. results/runs/bsc_grid_world/binary/quick-s0/row2, or an `effcomm train` --out",
    )
    ev.add_argument(
        "--episodes", type=int, default=10_000, help="fresh episodes, 1..10**6 (default 10K)"
    )
    ev.add_argument("--seed", type=int, default=12345, help="evaluation seed")

    pl = sub.add_parser("play", help="show episodes of a guided-robot run: grid, path, codewords")
    pl.add_argument("run_dir", help="a guided-robot run folder")
    pl.add_argument("--episodes", type=int, default=3, help="episodes to show, 1..1000 (default 3)")
    pl.add_argument("--seed", type=int, default=0, help="seed of the episodes")

    cb = sub.add_parser(
        "codebook",
        help="print and plot the code a channel-coding run learned, and its distance profile "
        "against Hamming(7,4)'s",
    )
    cb.add_argument("run_dir", help="a run folder, e.g. results/runs/ch_coding_awgn/a2c/quick-s0")
    cb.add_argument(
        "--rtol",
        type=float,
        default=0.02,
        help="a pair within (1 + RTOL) d_min counts as nearest, 0 <= RTOL < 1 (default 0.02)",
    )
    cb.add_argument(
        "--snr", type=float, default=4.7, help="SNR (dB) of the union bound printed (default 4.7)"
    )

    from effcomm.comm.cli import add_plot_parser, add_train_parser

    add_train_parser(sub)
    add_plot_parser(sub)
    return parser


def _cmd_list() -> int:
    from effcomm.experiments.registry import REGISTRY

    for fig in REGISTRY.values():
        print(f"{fig.name}: {fig.caption}")
        if fig.opt_in:
            print("  (opt-in, beyond the paper: only when named, never by `reproduce all`)")
        if fig.draws_from:
            print(f"  (figure only, no CSV) drawn from the {fig.draws_from} agents of the same OUT")
        for csv in fig.csvs:
            print(f"  Data/{csv.file}  x = {csv.x}")
            for col in csv.columns:
                state = "available"
                tag = " [extra]" if col.extra else ""
                if col.opt_in:
                    state += " (opt-in: only when named in --columns)"
                if col.split_rows:
                    state += " (a task per row: --jobs N trains N at once)"
                print(f"    {col.name:<22}{tag:<8} {state}")
    return 0


def _check_device(device: str) -> str:
    from effcomm.errors import UsageError

    if device not in ("cpu", "cuda") and not device.startswith("cuda:"):
        raise UsageError(f"--device must be cpu or cuda, got {device!r}")
    if device.startswith("cuda"):
        import torch

        if not torch.cuda.is_available():
            raise UsageError(
                "--device cuda: no CUDA device is available (torch.cuda.is_available())"
            )
    return device


def _parse_rows(text: str) -> list[float]:
    """``--rows 6,9`` -> ``[6.0, 9.0]``, or :class:`UsageError` naming the bad value."""
    from effcomm.errors import UsageError

    values = []
    for part in (p.strip() for p in text.split(",")):
        try:
            values.append(float(part))
        except ValueError:
            raise UsageError(f"--rows must be comma-separated numbers, got {part!r}") from None
    return values


def split_names(text: str) -> list[str]:
    """``--columns`` text -> names: split at the commas outside parentheses, so that
    ``"LB,REAL (MAX TARGET, HAMMING SCOUT)"`` gives two names."""
    names, depth, start = [], 0, 0
    for i, ch in enumerate(text + ","):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if ch == "," and depth <= 0:
            names.append(text[start:i].strip())
            start, depth = i + 1, 0
    return [n for n in names if n]


def _cmd_reproduce(args: argparse.Namespace, argv: list[str]) -> int:
    from effcomm.errors import UsageError, interrupted_status
    from effcomm.experiments.reproduce import (
        check_options,
        check_writable,
        figure_spec,
        reproduce,
        reproduce_all,
        select_columns,
        select_csvs,
        select_rows,
    )

    columns = csvs = None
    if args.columns is not None:
        columns = split_names(args.columns)
    if args.csv is not None:
        csvs = [c.strip() for c in args.csv.split(",") if c.strip()]
    rows = None if args.rows is None else _parse_rows(args.rows)
    _check_device(args.device)
    # Validate everything before touching --out.
    if args.figure == "all" or figure_spec(args.figure).drawer is not None:
        for flag, value in (("--columns", columns), ("--csv", csvs), ("--rows", rows)):
            if value is not None:
                raise UsageError(f"{flag} cannot be used with `reproduce {args.figure}`")
    else:
        fig = select_csvs(figure_spec(args.figure), csvs)
        select_columns(fig, columns)
        select_rows(fig, rows)
    check_options(args.fidelity, args.jobs, args.seeds, args.backend, args.address, args.seed)
    if args.threads is not None:
        if args.threads < 1:
            raise UsageError(f"--threads must be >= 1, got {args.threads}")
        import torch

        torch.set_num_threads(args.threads)
    out = check_writable(args.out)
    options = dict(
        fidelity=args.fidelity,
        seed=args.seed,
        jobs=args.jobs,
        device=args.device,
        progress=not args.no_progress,
        seeds=args.seeds,
        backend=args.backend,
        address=args.address,
        command=["effcomm", *argv],
    )
    try:
        if args.figure == "all":
            result = reproduce_all(out, **options)
        else:
            result = reproduce(args.figure, out, columns=columns, csvs=csvs, rows=rows, **options)
    except KeyboardInterrupt as e:
        print(
            f"effcomm: interrupted; finished points are kept in {out / 'runs'}: run the same "
            "command again to resume",
            file=sys.stderr,
        )
        return interrupted_status(e)
    for note in result.notes:
        if note not in result.live_notes:  # the sweep printed those as they happened
            print(f"note: {note}")
    if result.gains:
        print(
            "average gains (dB): over HAMMING at equal BLER | BLER ratio over HAMMING at equal "
            "SNR | gap to SP59 | gap to AE (KNOWN CHANNEL)"
        )
        for r in result.gains:
            print(
                f"  {r.FILE:<22} {r.COLUMN:<20} {r.GAIN_OVER_HAMMING_DB:+7.2f} | "
                f"{r.GAIN_BLER_RATIO_DB:+7.2f} | {r.GAP_TO_SP59_DB:+7.2f} | {r.GAP_TO_AE_DB:+7.2f}"
            )
    if result.crossings:
        print("SNR at the target BLER (dB, 95% interval) | gap to BEST FOUND CODE (ML) (dB, 95%)")
        for c in result.crossings:
            gap = (
                f"{c.GAP_TO_BEST_DB:+.3f} [{c.GAP_CI95_LO:+.3f}, {c.GAP_CI95_HI:+.3f}]"
                if c.GAP_TO_BEST_DB == c.GAP_TO_BEST_DB
                else "-"
            )
            print(
                f"  {c.COLUMN:<26} {c.SNR_DB:7.3f} [{c.SNR_CI95_LO:.3f}, {c.SNR_CI95_HI:.3f}] | "
                + gap
            )
    for p in result.csv_paths:
        print(f"CSV: {p}")
    for extra in (result.gains_path, result.crossings_path):
        if extra:
            print(f"CSV: {extra}")
    for p in result.seed_paths:
        print(f"CSV: {p} (each seed)")
    for p in result.png_paths:
        print(f"PNG: {p}")
    failed = len(result.failures)
    print(f"points: {result.cached} reused, {result.computed} computed, {failed} failed")
    if result.failures:  # each one was printed as a FAILED line when it failed
        print(
            f"effcomm: {len(result.failures)} task(s) failed (the FAILED lines above); the other "
            "points are written. Fix the cause and run the same command again: finished points "
            "are reused.",
            file=sys.stderr,
        )
        return 1
    return 0


def _cmd_status(args: argparse.Namespace) -> int:
    from effcomm.experiments.status import format_status, sweep_status

    print(format_status(sweep_status(args.out), verbose=args.verbose))
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from effcomm.experiments.report import write_report

    if args.time:
        from effcomm.experiments.timing import time_encode_decode

        t = time_encode_decode(args.out)
        print(
            f"encode+decode per message: learned {t['learned_us']:.2f} us, "
            f"Hamming(7,4) {t['hamming_us']:.2f} us ({t['run']})"
        )
    path, claims = write_report(args.out, lambda line: print(f"note: {line}", file=sys.stderr))
    for title, beyond in (("paper's claims", False), ("beyond the paper", True)):
        rows = [c for c in claims if c.beyond == beyond]
        counts = [f"{sum(c.status == s for c in rows)} {s}" for s in ("PASS", "FAIL", "NOT RUN")]
        print(f"{title}: {', '.join(counts)}")
    print(f"REPORT: {path}")
    return 0


#: the most episodes ``eval`` and ``play`` take (eval's envs are one tensor row each).
MAX_EVAL_EPISODES, MAX_PLAY_EPISODES = 10**6, 1000


def _cmd_run(args: argparse.Namespace) -> int:
    from effcomm.checks import check_int, check_seed
    from effcomm.errors import UsageError
    from effcomm.runs import RunError, is_finished

    high = MAX_PLAY_EPISODES if args.command == "play" else MAX_EVAL_EPISODES
    try:
        check_int("--episodes", args.episodes, 1, high)
        check_seed("--seed", args.seed)
    except ValueError as e:
        raise UsageError(str(e)) from None
    if not is_finished(args.run_dir):
        raise RunError(f"{args.run_dir} is not a finished run folder (no readable result.json)")
    from effcomm.comm.run import is_comm_run, is_ppo_run

    if is_ppo_run(args.run_dir):
        if args.command == "play":
            raise RunError(
                f"{args.run_dir} is an `effcomm train --algo ippo|mappo` run; `play` shows "
                "guided-robot runs (use `effcomm eval` for this one)"
            )
        from effcomm.comm.cli import run_ppo_eval

        return run_ppo_eval(args)
    if is_comm_run(args.run_dir):
        if args.command == "play":
            raise RunError(
                f"{args.run_dir} is an `effcomm train` run; `play` shows guided-robot runs "
                "(use `effcomm eval` for this one)"
            )
        from effcomm.comm.cli import run_eval

        return run_eval(args)
    from effcomm.train.guided_robot import load_trained

    run = load_trained(args.run_dir)  # RunError saying what is wrong with the folder
    try:
        if args.command == "play":
            print(run.play(args.episodes, args.seed))
            return 0
        stats = run.evaluate(args.episodes, args.seed)
    except (KeyError, ValueError, RuntimeError) as e:
        raise RunError(f"{args.run_dir} holds a corrupt guided-robot run ({e})") from None
    m = stats.mean
    print(
        f"{args.run_dir}: {m.value:.4f} +- {m.ci95:.4f} steps (95% CI) over {m.n} episodes, "
        f"{stats.truncated} hit t_max"
    )
    return 0


def _cmd_codebook(args: argparse.Namespace) -> int:
    from effcomm.errors import UsageError
    from effcomm.experiments.codebook import codebook_report

    if not 0.0 <= args.rtol < 1.0:
        raise UsageError(f"--rtol must be in [0, 1), got {args.rtol}")
    if not -100.0 <= args.snr <= 100.0:
        raise UsageError(f"--snr must be a number of dB in [-100, 100], got {args.snr}")
    text, png = codebook_report(args.run_dir, rtol=args.rtol, snr_db=args.snr)
    print(text)
    print(f"PNG: {png}")
    return 0


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM raises :class:`~effcomm.errors.Terminated` (a ``KeyboardInterrupt``) while a
    command runs, so that ``kill PID`` stops it as Ctrl-C does."""
    from effcomm.errors import Terminated

    def handler(signum: int, frame: object) -> None:
        raise Terminated

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (main() called from a thread): leave it alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``effcomm`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _build_parser().parse_args(argv)
    with _sigterm_as_interrupt():
        return _main(args, argv)


def _main(args: argparse.Namespace, argv: list[str]) -> int:
    from effcomm.errors import UsageError, interrupted_status
    from effcomm.runs import RunError

    try:
        if args.command == "list":
            return _cmd_list()
        if args.command == "status":
            return _cmd_status(args)
        if args.command == "report":
            return _cmd_report(args)
        if args.command == "codebook":
            return _cmd_codebook(args)
        if args.command in ("eval", "play"):
            return _cmd_run(args)
        if args.command in ("train", "plot"):
            from effcomm.comm.cli import run_plot, run_train

            try:
                return run_train(args) if args.command == "train" else run_plot(args)
            except ValueError as e:  # bad option values, named by the message
                raise UsageError(str(e)) from None
        return _cmd_reproduce(args, argv)
    except (UsageError, RunError) as e:
        print(f"effcomm: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        print(
            "effcomm: interrupted; finished files are complete, the rest were not written",
            file=sys.stderr,
        )
        return interrupted_status(e)
    except BrokenPipeError:  # the reader went away (`effcomm status OUT | head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as e:  # e.g. a full disk or a folder that became unwritable mid-run
        where = f" ({e.filename})" if e.filename else ""
        print(
            f"effcomm: error: cannot write{where}: {e.strerror or e}; finished points are kept",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())

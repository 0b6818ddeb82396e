"""Encode-decode time of a learned code against Hamming(7,4), for the claims report.

The paper: encoding and decoding take about 323 us with the learned scheme against 286 us with
Hamming(7,4) (+13%, an Intel Core i9). :func:`time_encode_decode` measures the same quantity on
this machine, one message at a time: ``decode(modulate(m))`` with no channel, for the A2C code
trained in ``OUT/runs/ch_coding_awgn/a2c/`` and for BPSK Hamming(7,4) with syndrome decoding of
hard decisions (as ``bench/bench_ch_coding.py`` does), and writes
``OUT/bench/encode_decode.json`` for ``effcomm report``.
"""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from effcomm.io import atomic_write

__all__ = ["BENCH_FILE", "best_time", "time_encode_decode"]

BENCH_FILE = "bench/encode_decode.json"
_RUNS = "runs/ch_coding_awgn/a2c"


def best_time(fn: Callable[[], object], repeats: int) -> float:
    """The fastest of ``repeats`` timed calls of ``fn`` (seconds), after one warm-up call."""
    fn()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def time_encode_decode(out: str | Path, repeats: int = 20, inner: int = 2000) -> dict[str, Any]:
    """Time one-message encode + decode of OUT's A2C code and of Hamming(7,4); write and return
    ``OUT/bench/encode_decode.json`` (``learned_us``, ``hamming_us``, per message, best of
    ``repeats`` means over ``inner`` calls).

    Raises:
        UsageError: OUT has no finished A2C run of ``ch_coding_bler``, or a bad count.
    """
    from effcomm.codes import Hamming74
    from effcomm.errors import UsageError
    from effcomm.runs import RunError, is_finished, load_run
    from effcomm.train.channel_coding import TrainedCode

    for name, v in (("repeats", repeats), ("inner", inner)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise UsageError(f"{name} must be an integer >= 1, got {v!r}")
    out = Path(out)
    runs = sorted(p for p in (out / _RUNS).glob("*") if is_finished(p))
    if not runs:
        raise UsageError(
            f"{out / _RUNS} holds no finished A2C run: run `effcomm reproduce ch_coding_bler "
            f"--out {out}` first"
        )
    try:
        _, state, _ = load_run(runs[0])
        code = TrainedCode.from_state_dict(state)
    except (RunError, KeyError) as e:
        raise UsageError(f"{runs[0]} cannot be loaded ({e})") from None
    ham = Hamming74()
    m = torch.randint(16, (1,), generator=torch.Generator().manual_seed(0))

    def learned() -> None:
        for _ in range(inner):
            code.decode(code.modulate(m))

    # Hamming74's arithmetic without its argument checks (about 15 us a call), which the
    # learned code's modulate/decode do not make either: the codes are timed, not the checks.
    weights = 1 << torch.arange(7)

    def hamming() -> None:
        for _ in range(inner):
            y = ham.symbols[m]  # = ham.modulate(m)
            ham.hard_table[((y < 0).long() * weights).sum(-1)]  # = ham.decode_hard_symbols(y)

    with torch.inference_mode():
        learned_s = best_time(learned, repeats) / inner
        hamming_s = best_time(hamming, repeats) / inner
    result = {
        "learned_us": learned_s * 1e6,
        "hamming_us": hamming_s * 1e6,
        "run": runs[0].relative_to(out).as_posix(),
        "machine": platform.processor() or platform.machine(),
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "repeats": repeats,
        "inner": inner,
    }
    text = json.dumps(result, indent=1) + "\n"
    atomic_write(out / BENCH_FILE, lambda tmp: tmp.write_text(text))
    return result

"""``effcomm report OUT``: ``OUT/REPORT.md``, every figure of OUT and the paper's claims checked
against OUT's CSVs, each PASS, FAIL or NOT RUN.

Most checks compare point estimates averaged over the x grid (the rows where both curves have a
value); a few use the CSVs' 95% intervals, and say so in their text (among them "A2C converges
fastest": A2C first beyond the intervals, to the worst best BLER among the methods that learned,
:data:`LEARNED_BLER`). The table gives the numbers behind each verdict. A claim
is NOT RUN when a CSV or column it needs is missing, and PASS only when every panel that was run
passes. Grid-world values are average steps (lower is better); channel-coding gains are average
gains in dB from ``Data/ch_coding_gains.csv`` (:mod:`effcomm.experiments.gains`). The paper's gain
figures are checked under both readings of "gain", each its own claim: the horizontal one (SNR saved
at equal BLER, ``GAIN_OVER_HAMMING_DB``) and the vertical one (BLER ratio at equal SNR,
``GAIN_BLER_RATIO_DB``); "SP59 caps the gain" is checked per reading too.

The encode-decode time claim reads ``OUT/bench/encode_decode.json``,
``{"learned_us": ..., "hamming_us": ...}`` (microseconds per message of the learned code and of
Hamming(7,4), written by ``effcomm report OUT --time``, :mod:`effcomm.experiments.timing`);
without it the claim is NOT RUN.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple, TypeVar

from effcomm.baselines.bounds import bler_ratio_gain_db, snr_gain_db
from effcomm.experiments.aggregate import seed_mean_ci
from effcomm.experiments.crossings import CROSSINGS_FILE, REFERENCE_COLUMN, read_crossings
from effcomm.experiments.csvio import read_table
from effcomm.experiments.gains import GAINS_FILE
from effcomm.experiments.registry import JOINT_KINDS, REGISTRY
from effcomm.experiments.seed_table import SeedRow, read_seed_table, seed_table_path
from effcomm.io import atomic_write

__all__ = [
    "GAIN_READINGS",
    "PAPER_GAINS_DB",
    "PAPER_GAIN_TOL_DB",
    "REPORT_FILE",
    "Claim",
    "evaluate_claims",
    "first_step_below",
    "write_report",
]

REPORT_FILE = "REPORT.md"
BENCH_FILE = "bench/encode_decode.json"
#: the paper's average gains over Hamming(7,4) on AWGN, dB.
PAPER_GAINS_DB = {"DDPG": 1.24, "REINFORCE": 2.58, "A2C": 3.70}
#: our tolerance for "our average gain is the paper's" (dB), under either reading. A quarter dB:
#: about 5 times the Monte-Carlo 95% half-width of the BLER-ratio gain at ``default`` (0.05 dB)
#: and 1.5 to 3.5 times the change between the two ``default`` runs recorded in
#: docs/results.md (0.07 to 0.16 dB; one seed each, so the spread over seeds is not known).
PAPER_GAIN_TOL_DB = 0.25
#: the two readings of "average gain": (name, gains column, what it measures).
GAIN_READINGS = (
    ("horizontal", "GAIN_OVER_HAMMING_DB", "SNR saved at equal BLER"),
    ("BLER-ratio", "GAIN_BLER_RATIO_DB", "mean 10 log10(BLER_HAMMING / BLER) at equal SNR"),
)
#: the paper's encode-decode time increase of the learned scheme over Hamming(7,4).
PAPER_TIME_RATIO = 323 / 286
#: our threshold for "close to the known-channel autoencoder" (dB).
AE_GAP_DB = 1.0
#: issue 22's target over bursty noise: A2C this close to AE (KNOWN CHANNEL) (dB).
BN_AE_GAP_DB = 0.2
#: issue 22's target over AWGN: a model-free code this close to the best code found (dB), at
#: the upper end of the gap's 95% interval.
BEST_CODE_GAP_DB = 0.05
#: our tolerance for "no scheme beats SP59" (dB; interpolation and Monte-Carlo error).
SP59_TOLERANCE_DB = 0.1

PASS, FAIL, NOT_RUN = "PASS", "FAIL", "NOT RUN"
_T = TypeVar("_T")


@dataclass(frozen=True)
class Claim:
    """One row of the claims table."""

    claim: str
    data: str
    ours: str
    paper: str
    status: str
    beyond: bool = False


Table = tuple[list[float], dict[str, list[float]]]


#: the paper's joint-learning kinds (its recipe; the opt-in columns vary it).
_PAPER_JOINT_KINDS = frozenset(
    name for name, k in JOINT_KINDS.items()
    if (k.scout_recipe, k.real_recipe, k.noise_curriculum) == ("learning", "paper-ddpg", 0.0)
)  # fmt: skip


class _Data:
    """The CSVs of ``OUT/Data``, read once each (None when missing or unreadable; an unreadable
    one is reported through ``on_note``)."""

    def __init__(self, out: Path, on_note: Callable[[str], None] | None = None) -> None:
        self.dir = out / "Data"
        self._cache: dict[str, Table | None] = {}
        self._seeds: dict[str, list[SeedRow] | None] = {}
        self.on_note = on_note or (lambda _line: None)
        self._gains: dict[tuple[str, str], dict[str, float]] | None = None

    def episodes_at_t_max(
        self, kinds: frozenset[str] = _PAPER_JOINT_KINDS
    ) -> list[tuple[str, str, float, int]]:
        """``(csv file, column, x, episodes)`` for every point of the columns of ``kinds`` (by
        default the paper's joint columns) in ``OUT/runs`` whose greedy evaluation had episodes
        at t_max (``task_result.json``'s ``truncated``), sorted; a folder that does not read is
        skipped."""
        found = []
        for task_file in sorted(self.dir.parent.glob("runs/*/*/*/**/task.json")):
            try:
                task = json.loads(task_file.read_text())
                if task["column"]["kind"] not in kinds:
                    continue
                result = json.loads((task_file.parent / "task_result.json").read_text())
                infos = result["result"]["infos"]
                points = task["csv"]["points"]
                for row, info in zip(task["rows"], infos, strict=True):
                    if int(info.get("truncated", 0)) > 0:
                        found.append((task["csv"]["file"], task["column"]["name"],
                                      float(points[row]), int(info["truncated"])))  # fmt: skip
            except (OSError, ValueError, KeyError, TypeError, IndexError):
                continue
        return sorted(found)

    def table(self, file: str) -> Table | None:
        if file not in self._cache:
            self._cache[file] = self._read(self.dir / file, _read_checked, "its claims are NOT RUN")
        return self._cache[file]

    def seed_rows(self, file: str) -> list[SeedRow] | None:
        """The rows of ``file``'s seed table (``Data/<name>_seeds.csv``, written by runs over
        several seeds), read once; None when it is missing or unreadable (noted: its claims
        fall back to the CSV's intervals)."""
        if file not in self._seeds:
            self._seeds[file] = self._read(seed_table_path(self.dir / file),
                                           lambda p: read_seed_table(p)[1],
                                           "its CSV's intervals are used instead")  # fmt: skip
        return self._seeds[file]

    def _read(self, path: Path, reader: Callable[[Path], _T], fallback: str) -> _T | None:
        """``reader(path)``; None when the file is missing, or unreadable (noted with what the
        report does instead, ``fallback``)."""
        try:
            return reader(path)
        except FileNotFoundError:
            return None
        except (OSError, ValueError, IndexError) as e:
            self.on_note(f"{path} is unreadable ({e}): {fallback}")
            return None

    def gains(self) -> dict[tuple[str, str], dict[str, float]]:
        """``(file, column) -> {GAIN_OVER_HAMMING_DB: ..., ...}`` (read once)."""
        if self._gains is None:
            self._gains = self._read_gains()
        return self._gains

    def _read_gains(self) -> dict[tuple[str, str], dict[str, float]]:
        path = self.dir / GAINS_FILE
        try:
            with path.open(newline="") as f:
                rows = list(csv.DictReader(f))
        except FileNotFoundError:
            return {}
        except (OSError, ValueError) as e:  # ValueError: not UTF-8, a NUL byte
            self.on_note(f"{path} is unreadable ({e}): its claims are NOT RUN")
            return {}
        out = {}
        for r in rows:
            if not isinstance(r.get("FILE"), str) or not isinstance(r.get("COLUMN"), str):
                self.on_note(f"{path} is unreadable (a row without FILE, COLUMN): its claims "
                             "are NOT RUN")  # fmt: skip
                return {}
            vals = {k: _float(v) for k, v in r.items() if k not in ("FILE", "COLUMN")}
            out[(r["FILE"], r["COLUMN"])] = vals
        return out


def _read_checked(path: Path) -> Table:
    """``(xs, columns)`` of a CSV that :func:`~effcomm.experiments.csvio.write_table` wrote
    whole, else ``ValueError`` saying what is wrong (garbage, or cut short by a crash)."""
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError("not a text file") from None
    if not text.endswith("\n"):  # every row written ends with a newline
        raise ValueError("truncated: the last line is incomplete" if text else "empty")
    rows = list(csv.reader(text.splitlines()))
    if len(rows) < 2 or len(rows[0]) < 2:
        raise ValueError("no header and data rows")
    width = len(rows[0])
    for i, r in enumerate(rows[1:], 2):
        if len(r) != width:
            raise ValueError(f"line {i} has {len(r)} fields, the header {width}")
    _, xs, cols = read_table(path)
    if not all(math.isfinite(x) for x in xs):
        raise ValueError("an x value is not a finite number")
    return xs, cols


def _float(v: str | None) -> float:
    try:
        return float(v) if v is not None else math.nan
    except ValueError:
        return math.nan


def _best(table: dict[str, list[float]], cols: Sequence[str]) -> list[float] | None:
    """Row-wise minimum over the available ``cols`` (None if none is there)."""
    have = [table[c] for c in cols if c in table]
    if not have:
        return None
    out = []
    for vals in zip(*have, strict=True):
        finite = [v for v in vals if math.isfinite(v)]
        out.append(min(finite) if finite else math.nan)
    return out


def _mean_diff(a: list[float], b: list[float], rows: Sequence[int] | None = None) -> float:
    """Mean of ``a - b`` over ``rows`` (default all) where both are finite; NaN if none."""
    rows = range(len(a)) if rows is None else rows
    d = [a[i] - b[i] for i in rows if math.isfinite(a[i]) and math.isfinite(b[i])]
    return sum(d) / len(d) if d else math.nan


def _verdict(ok: list[bool | None]) -> str:
    """PASS if every check run passed, FAIL if one failed, NOT RUN if none ran."""
    ran = [o for o in ok if o is not None]
    if not ran:
        return NOT_RUN
    return PASS if all(ran) else FAIL


def _fmt(v: float, unit: str = "") -> str:
    return "n/a" if not math.isfinite(v) else f"{v:+.2f}{unit}"


# ------------------------------------------------------------------------------ grid world
_SEP = ("HAMMING (HC)", "HAMMING (RC)")
_JOINT = ("BINARY", "REAL")


def _grid_panels(channel: str) -> list[tuple[str, tuple[str, ...], tuple[str, ...], str]]:
    """(file, joint columns, separate columns, panel) for the claim "joint beats separate"."""
    if channel == "bsc":
        return [
            ("bsc_grid_world.csv", ("BINARY",), _SEP, "δ=0"),
            (
                "bsc_grid_world.csv",
                ("BINARY_NOISY",),
                ("HAMMING_NOISY (HC)", "HAMMING_NOISY (RC)"),
                "δ=0.05",
            ),
        ]
    if channel == "awgn":
        return [
            ("awgn_grid_world.csv", _JOINT, _SEP, "δ=0"),
            ("awgn_grid_world_noisy.csv", _JOINT, _SEP, "δ=0.05"),
        ]
    return [
        (f"bn_grid_world{n}_{p}.csv", _JOINT, _SEP, f"δ={d}, p_b={pb}")
        for p, pb in (("p01", 0.1), ("p02", 0.2))
        for n, d in (("", 0), ("_noisy", 0.05))
    ]


def _noisy_rows(file: str, xs: list[float]) -> list[int]:
    """Rows with channel noise (the BSC's p_e = 0 row is noiseless: no gap to measure there)."""
    return [i for i, x in enumerate(xs) if not (file.startswith("bsc") and x == 0)]


def _gap(data: _Data, file: str, joint, sep) -> tuple[float, float, float] | None:
    """(mean best separate, mean best joint, mean gap) in steps, or None if not run."""
    t = data.table(file)
    if t is None:
        return None
    xs, table = t
    j, s = _best(table, joint), _best(table, sep)
    if j is None or s is None:
        return None
    rows = _noisy_rows(file, xs)
    zero = [0.0] * len(xs)
    gap = _mean_diff(s, j, rows)
    return _mean_diff(s, zero, rows), _mean_diff(j, zero, rows), gap


def _joint_beats_separate(data: _Data, channel: str, name: str) -> Claim:
    parts, ok = [], []
    for file, joint, sep, panel in _grid_panels(channel):
        g = _gap(data, file, joint, sep)
        if g is None or not math.isfinite(g[2]):
            continue
        parts.append(f"{panel}: joint {g[1]:.2f} vs separate {g[0]:.2f} steps")
        ok.append(g[2] > 0)
    files = sorted({p[0] for p in _grid_panels(channel)})
    return Claim(
        f"Joint learning beats separate learning (Hamming(7,4)) over {name}",
        ", ".join(files),
        ("; ".join(parts) + " (means over the noisy points; to pass: joint's mean below)")
        if parts
        else "not run",
        "joint below separate at every noisy point",
        _verdict(ok),
    )


def _awgn_panels(data: _Data, real: str, binary: str = "BINARY"):
    """``(panel, xs, table)`` of each awgn_grid_world panel that has ``binary`` and ``real``."""
    for file, panel in (("awgn_grid_world.csv", "δ=0"), ("awgn_grid_world_noisy.csv", "δ=0.05")):
        t = data.table(file)
        if t is not None and binary in t[1] and real in t[1]:
            yield panel, *t


def _real_vs_bpsk(data: _Data, real: str = "REAL", binary: str = "BINARY") -> list[Claim]:
    """The paper's two REAL claims for the column ``real`` against ``binary`` (REAL against
    BINARY, or an opt-in recipe against the BINARY column of the same scout)."""
    parts, ok, low_parts, low_ok = [], [], [], []
    for panel, xs, table in _awgn_panels(data, real, binary):
        gain = _mean_diff(table[binary], table[real])
        if not math.isfinite(gain):
            continue
        parts.append(f"{panel}: BPSK − {real} = {gain:+.2f} steps")
        ok.append(gain > 0)
        half = len(xs) // 2
        lo = _mean_diff(table[binary], table[real], range(half))
        hi = _mean_diff(table[binary], table[real], range(half, len(xs)))
        low_parts.append(f"{panel}: gain {_fmt(lo)} at SNR ≤ {xs[half - 1]:g} dB, {_fmt(hi)} above")
        low_ok.append(lo > hi if math.isfinite(lo) and math.isfinite(hi) else None)
    src = "awgn_grid_world.csv, awgn_grid_world_noisy.csv"
    return [
        Claim(
            f"{real} channel inputs beat BPSK (joint learning, AWGN)",
            src,
            "; ".join(parts) or "not run",
            f"{real} below {binary}",
            _verdict(ok),
        ),
        Claim(
            f"{real}'s gain over BPSK is largest at low SNR",
            src,
            "; ".join(low_parts) or "not run",
            "largest gap at low SNR",
            _verdict(low_ok),
        ),
    ]


def _real_max_vs_bpsk(data: _Data) -> list[Claim]:
    """The issue's "REAL no worse than BINARY at every SNR" for the opt-in ``REAL (MAX TARGET,
    HAMMING SCOUT)`` column against ``BINARY (HAMMING SCOUT)`` (the same fixed scout), within
    the 95% intervals (it was measured level with it at the full budget, so a strict "below"
    would be a coin flip), and the paper's low-SNR claim; only where both were run."""
    real, binary = "REAL (MAX TARGET, HAMMING SCOUT)", "BINARY (HAMMING SCOUT)"
    parts, ok = [], []
    for panel, xs, table in _awgn_panels(data, real, binary):
        zero = [0.0] * len(xs)
        ci_r, ci_b = table.get(real + "_CI95", zero), table.get(binary + "_CI95", zero)
        worse = []
        for i, x in enumerate(xs):
            r, b = table[real][i], table[binary][i]
            if not (math.isfinite(r) and math.isfinite(b)):
                continue
            margin = math.hypot(ci_r[i], ci_b[i]) if math.isfinite(ci_r[i] + ci_b[i]) else 0.0
            ok.append(r - b <= margin)
            if r - b > margin:
                worse.append(f"{x:g} dB ({r - b:+.2f} > {margin:.2f})")
        parts.append(f"{panel}: worse at " + ", ".join(worse) if worse else f"{panel}: no worse")
    if not ok:
        return []
    low = _real_vs_bpsk(data, real, binary)[1]
    return [
        Claim(
            f"{real} is no worse than {binary} at every SNR (AWGN)",
            "awgn_grid_world.csv, awgn_grid_world_noisy.csv",
            "; ".join(parts) + " (REAL − BINARY within the 95% half-width of the difference)",
            "(beyond the paper)",
            _verdict(ok),
            True,
        ),
        replace(low, paper="(beyond the paper)", beyond=True),
    ]


def _bursty_gap(data: _Data) -> Claim:
    parts, ok = [], []
    for noisy, panel in (("", "δ=0"), ("_noisy", "δ=0.05")):
        awgn = _gap(data, f"awgn_grid_world{noisy}.csv", _JOINT, _SEP)
        if awgn is None or not math.isfinite(awgn[2]):
            continue
        for p in ("p01", "p02"):
            bn = _gap(data, f"bn_grid_world{noisy}_{p}.csv", _JOINT, _SEP)
            if bn is None or not math.isfinite(bn[2]):
                continue
            parts.append(f"{panel} {p}: BN gap {bn[2]:+.2f} vs AWGN gap {awgn[2]:+.2f} steps")
            ok.append(bn[2] > awgn[2])
    return Claim(
        "The gain of joint learning over separation is larger with bursty noise",
        "awgn_grid_world*.csv, bn_grid_world*.csv",
        "; ".join(parts) or "not run",
        "more pronounced improvement over separation with BN",
        _verdict(ok),
    )


def _bandwidth(data: _Data) -> Claim:
    m7, m10 = data.table("awgn_grid_world.csv"), data.table("awgn_grid_world_m10.csv")
    parts, ok = [], []
    if m7 is not None and m10 is not None and len(m7[0]) == len(m10[0]):
        for col in _JOINT:
            if col in m7[1] and col in m10[1]:
                d = _mean_diff(m7[1][col], m10[1][col])
                if math.isfinite(d):
                    parts.append(f"{col}: M=7 − M=10 = {d:+.2f} steps")
                    ok.append(d > 0)
    return Claim(
        "M = 10 channel uses beat M = 7",
        "awgn_grid_world.csv, awgn_grid_world_m10.csv",
        "; ".join(parts) or "not run",
        "fewer steps with M = 10",
        _verdict(ok),
    )


# --------------------------------------------------------------------------- channel coding
_NO_OVERLAP = "not comparable: its BLER curve does not overlap HAMMING's (e.g. it did not learn)"


def _gain(gains, file: str, col: str, key: str = "GAIN_OVER_HAMMING_DB") -> float | None:
    """The gain over HAMMING (``key``: which reading) of ``col`` in ``file``: None if not run
    (or the gains file predates the reading), -inf if the column ran but its curve cannot be
    compared with HAMMING's (a flat, untrained curve)."""
    row = gains.get((file, col))
    if row is None or key not in row:
        return None
    g = row[key]
    return g if math.isfinite(g) else -math.inf


def _sp59_caps(data: _Data, file: str = "ch_coding_awgn.csv") -> dict[str, float]:
    """SP59's own gain over HAMMING under each reading (gains column -> dB): what no code of
    16 words in 7 channel uses can exceed. NaN where the CSV or a column is missing."""
    caps = {key: math.nan for _, key, _ in GAIN_READINGS}
    t = data.table(file)
    if t is None or "SP59" not in t[1] or "HAMMING" not in t[1]:
        return caps
    xs, table = t
    with contextlib.suppress(ValueError):  # curves that cannot be compared: NaN
        caps["GAIN_OVER_HAMMING_DB"] = snr_gain_db(xs, table["SP59"], xs, table["HAMMING"])
    with contextlib.suppress(ValueError):
        caps["GAIN_BLER_RATIO_DB"] = bler_ratio_gain_db(table["SP59"], table["HAMMING"])
    return caps


def _paper_gain_claims(data: _Data) -> list[Claim]:
    """One claim per column and reading: our average gain over HAMMING (AWGN) against the
    paper's, PASS within :data:`PAPER_GAIN_TOL_DB`."""
    gains, awgn, caps = data.gains(), "ch_coding_awgn.csv", _sp59_caps(data)
    claims = []
    for reading, key, meaning in GAIN_READINGS:
        cap = caps[key]
        cap_text = f"; SP59 {cap:+.2f} dB" if math.isfinite(cap) else ""
        for col, paper in PAPER_GAINS_DB.items():
            g = _gain(gains, awgn, col, key)
            if g is None:
                status, ours = NOT_RUN, "not run"
            elif g == -math.inf:
                status, ours = FAIL, "not comparable (its curve cannot be read against HAMMING's)"
            else:
                ci = gains[(awgn, col)].get(f"{key}_CI95", math.nan)
                ours = f"{g:+.2f}" + (f" ± {ci:.2f}" if math.isfinite(ci) else "") + " dB"
                ours += f" (ours − paper {g - paper:+.2f} dB{cap_text})"
                status = PASS if abs(g - paper) <= PAPER_GAIN_TOL_DB else FAIL
            claims.append(
                Claim(
                    f"{col}'s average gain over Hamming(7,4) is the paper's, {reading} reading "
                    f"({meaning}, AWGN)",
                    f"{GAINS_FILE} ({awgn}: {key})",
                    ours,
                    f"{paper:+.2f} dB (PASS within {PAPER_GAIN_TOL_DB:g} dB)",
                    status,
                )
            )
    return claims


def _sp59_cap_claims(data: _Data) -> list[Claim]:
    """Per reading: is every gain the paper reports below SP59's own gain over HAMMING? Under a
    reading where it is not, the paper's figure is out of reach of any (7,4) code."""
    caps, claims = _sp59_caps(data), []
    worst = max(PAPER_GAINS_DB.values())
    for reading, key, meaning in GAIN_READINGS:
        cap = caps[key]
        if math.isfinite(cap):
            over = [c for c, v in PAPER_GAINS_DB.items() if v > cap]
            ours = f"SP59's gain over HAMMING {cap:+.2f} dB; the paper's largest {worst:+.2f} dB"
            ours += f" ({', '.join(over)} above the cap)" if over else " (all below the cap)"
            status = FAIL if over else PASS
        else:
            status, ours = NOT_RUN, "not run (needs HAMMING and SP59 in ch_coding_awgn.csv)"
        claims.append(
            Claim(
                f"Under the {reading} reading ({meaning}) the paper's gains are possible: "
                "SP59 caps the gain above them",
                "ch_coding_awgn.csv (HAMMING, SP59)",
                ours,
                "(beyond the paper)",
                status,
                beyond=True,
            )
        )
    return claims


def _gain_text(g: float) -> str:
    return _NO_OVERLAP if g == -math.inf else f"{g:+.2f} dB average SNR gain"


def _gain_claims(data: _Data) -> list[Claim]:
    gains = data.gains()
    claims = []
    awgn = "ch_coding_awgn.csv"
    for col, paper in PAPER_GAINS_DB.items():
        g = _gain(gains, awgn, col)
        status = NOT_RUN if g is None else (PASS if g > 0 else FAIL)
        ours = "not run" if g is None else _gain_text(g)
        claims.append(
            Claim(
                f"{col} beats Hamming(7,4) over AWGN",
                f"{GAINS_FILE} ({awgn})",
                ours,
                f"{paper:+.2f} dB",
                status,
            )
        )
    parts, ok = [], []
    for file in ("ch_coding_bn01.csv", "ch_coding_bn02.csv"):
        for col in PAPER_GAINS_DB:
            g = _gain(gains, file, col)
            if g is not None:
                shown = "not comparable" if g == -math.inf else f"{g:+.2f} dB"
                parts.append(f"{file[10:14]} {col} {shown}")
                ok.append(g > 0)
    claims.append(
        Claim(
            "The learned codes beat Hamming(7,4) over bursty noise",
            f"{GAINS_FILE} (ch_coding_bn0*.csv)",
            "; ".join(parts) or "not run",
            "improved performance with the learning algorithms",
            _verdict(ok),
        )
    )
    # The ranking under each reading; PASS only when it holds under every reading written.
    parts, ok = [], []
    for reading, key, _ in GAIN_READINGS:
        g = {c: _gain(gains, awgn, c, key) for c in PAPER_GAINS_DB}
        if not all(v is not None for v in g.values()):
            continue
        ok.append(g["A2C"] > g["REINFORCE"] > g["DDPG"])
        parts.append(
            f"{reading}: "
            + ", ".join(
                f"{c} {v:+.2f} dB" if v > -math.inf else f"{c} not comparable" for c, v in g.items()
            )
        )
    claims.append(
        Claim(
            "A2C beats REINFORCE beats DDPG (AWGN)",
            f"{GAINS_FILE} ({awgn})",
            "; ".join(parts) or "not run",
            "3.70 > 2.58 > 1.24 dB",
            _verdict(ok),
        )
    )
    return claims + _paper_gain_claims(data)


#: a convergence curve whose best BLER stays above this did not learn (chance: 15/16 for B = 4).
LEARNED_BLER = 0.5


def first_step_below(xs: list[float], ys: list[float], level: float) -> float:
    """The first ``x`` whose finite ``y`` is at or below ``level`` (``inf`` if none)."""
    for x, y in zip(xs, ys, strict=True):
        if math.isfinite(y) and y <= level:
            return x
    return math.inf


def _convergence(data: _Data) -> Claim:
    t = data.table("conv_ch_code.csv")
    cols = ("DDPG", "REINFORCE", "A2C")
    if t is None or not all(c in t[1] for c in cols):
        return Claim(
            "A2C converges fastest (BLER at 5 dB over training)",
            "conv_ch_code.csv",
            "not run",
            "A2C converges the quickest",
            NOT_RUN,
        )
    xs, table = t
    best = {c: min((v for v in table[c] if math.isfinite(v)), default=math.inf) for c in cols}
    # A method that never gets below LEARNED_BLER did not learn; it must not set the level (at
    # `paper` REINFORCE stays near chance, and "every method reaches 0.85" says nothing).
    learned = [c for c in cols if best[c] <= LEARNED_BLER]
    if "A2C" not in learned:
        return Claim(
            "A2C converges fastest (BLER at 5 dB over training)",
            "conv_ch_code.csv",
            f"A2C did not learn (best BLER {best['A2C']:.3g})",
            "A2C converges the quickest",
            FAIL,
        )
    # The BLER level every learning method reaches: the worst of their best BLERs.
    level = max(best[c] for c in learned)
    steps = {c: first_step_below(xs, table[c], level) for c in cols}
    # Beyond the intervals: A2C's curve at its upper 95% bound reaches the level no later than
    # the others' curves at their lower bounds (the CSV's _CI95: the t-interval across seeds,
    # or the binomial one of a single seed; none in the CSV counts as zero).
    zero = [0.0] * len(xs)

    def shifted(c: str, sign: float) -> list[float]:
        ci = table.get(c + "_CI95", zero)
        return [
            v + sign * (h if math.isfinite(h) else 0.0) for v, h in zip(table[c], ci, strict=True)
        ]

    sure = first_step_below(xs, shifted("A2C", +1.0), level)
    soonest = {c: first_step_below(xs, shifted(c, -1.0), level) for c in ("DDPG", "REINFORCE")}
    ok = math.isfinite(sure) and sure <= min(soonest.values())
    ours = f"episodes to BLER ≤ {level:.3g}: " + ", ".join(
        f"{c} {s:,.0f}" if c in learned else f"{c} did not learn (best BLER {best[c]:.3g})"
        for c, s in steps.items()
    )
    if (
        not ok
        and math.isfinite(steps["A2C"])
        and steps["A2C"] <= min(steps["DDPG"], steps["REINFORCE"])
    ):
        ours += (
            f" (first, but not beyond the 95% intervals: A2C's upper bound at {sure:,.0f}, "
            + ", ".join(f"{c}'s lower at {s:,.0f}" for c, s in soonest.items())
            + ")"
        )
    return Claim(
        "A2C converges fastest (BLER at 5 dB over training)",
        "conv_ch_code.csv",
        ours,
        "A2C converges the quickest",
        PASS if ok else FAIL,
    )


def _timing(out: Path) -> Claim:
    name = "The learned code's encode-decode time is within 13% of Hamming(7,4)'s"
    paper = f"323 vs 286 µs (+{PAPER_TIME_RATIO - 1:.0%})"
    try:
        bench = json.loads((out / BENCH_FILE).read_text())
        learned, hamming = float(bench["learned_us"]), float(bench["hamming_us"])
    except (OSError, ValueError, KeyError, TypeError):
        return Claim(name, BENCH_FILE, "not run (no bench result)", paper, NOT_RUN)
    ratio = learned / hamming
    ours = f"{learned:.2f} vs {hamming:.2f} µs ({ratio - 1:+.0%})"
    return Claim(name, BENCH_FILE, ours, paper, PASS if ratio <= 1.13 else FAIL)


# -------------------------------------------------------------------------------- beyond
def _default_files() -> set[str]:
    """The CSV files of the figures that are not opt-in: the claims' usual scope, whatever
    opt-in variants (ch_coding_bler_bn_time_scales) an OUT also holds."""
    return {csv.file for fig in REGISTRY.values() if not fig.opt_in for csv in fig.csvs}


def _beyond(data: _Data) -> list[Claim]:
    gains = data.gains()
    sp, ok = [], []
    ae, ae_ok = [], []
    default_files = _default_files()
    for (file, col), g in sorted(gains.items()):
        v = g.get("GAP_TO_SP59_DB", math.nan)
        if math.isfinite(v):
            sp.append(f"{file.removesuffix('.csv')[10:]} {col} {v:+.2f} dB")
            ok.append(v >= -SP59_TOLERANCE_DB)
        a = g.get("GAP_TO_AE_DB", math.nan)
        if col == "A2C" and math.isfinite(a) and file in default_files:
            ae.append(f"{file.removesuffix('.csv')[10:]} {a:+.2f} dB")
            ae_ok.append(a <= AE_GAP_DB)
    claims = [
        *_sp59_cap_claims(data),
        Claim(
            "No learned code beats the SP59 sphere-packing bound (sanity)",
            GAINS_FILE,
            "gap to SP59: " + "; ".join(sp) if sp else "not run",
            "(beyond the paper)",
            _verdict(ok),
            beyond=True,
        ),
        Claim(
            f"A2C is within {AE_GAP_DB:g} dB of AE (KNOWN CHANNEL)",
            GAINS_FILE,
            "gap to AE: " + "; ".join(ae) if ae else "not run",
            "(beyond the paper)",
            _verdict(ae_ok),
            beyond=True,
        ),
    ]
    t = data.table("ch_coding_awgn.csv")
    if t is not None and "HAMMING" in t[1] and "HAMMING (SOFT)" in t[1]:
        d = _mean_diff(t[1]["HAMMING"], t[1]["HAMMING (SOFT)"])
        soft_ok = all(s < h for s, h in zip(t[1]["HAMMING (SOFT)"], t[1]["HAMMING"], strict=True))
        claims.append(
            Claim(
                "Soft-decision ML decoding beats syndrome decoding at every SNR",
                "ch_coding_awgn.csv",
                f"mean BLER difference {d:.3g}",
                "(beyond the paper)",
                PASS if soft_ok else FAIL,
                beyond=True,
            )
        )
    else:
        claims.append(
            Claim(
                "Soft-decision ML decoding beats syndrome decoding at every SNR",
                "ch_coding_awgn.csv",
                "not run",
                "(beyond the paper)",
                NOT_RUN,
                beyond=True,
            )
        )
    return claims


def _bn_target(data: _Data, col: str) -> Claim:
    """Issue 22's target over bursty noise for ``col``: below HAMMING at every SNR (point
    estimates; the text counts the points whose intervals do not overlap) and within
    :data:`BN_AE_GAP_DB` of AE (KNOWN CHANNEL) (horizontal gap), in both p_b CSVs."""
    name = f"{col} below HAMMING at every SNR, within {BN_AE_GAP_DB:g} dB of AE (bursty noise)"
    files = ("ch_coding_bn01.csv", "ch_coding_bn02.csv")
    parts, ok = [], []
    for file in files:
        t = data.table(file)
        if t is None or col not in t[1] or "HAMMING" not in t[1]:
            continue
        cols = t[1]
        y, h = cols[col], cols["HAMMING"]
        yc, hc = cols.get(f"{col}_CI95", [0.0] * len(y)), cols.get("HAMMING_CI95", [0.0] * len(h))
        below = sum(a < b for a, b in zip(y, h, strict=True))
        clear = sum(a + ca < b - cb for a, ca, b, cb in zip(y, yc, h, hc, strict=True))
        gap = data.gains().get((file, col), {}).get("GAP_TO_AE_DB", math.nan)
        parts.append(f"{file[10:14]}: below at {below}/{len(y)} SNRs ({clear} beyond the "
                     f"intervals), gap to AE {gap:+.2f} dB")  # fmt: skip
        ok.append(below == len(y) and math.isfinite(gap) and gap <= BN_AE_GAP_DB)
    return Claim(name, ", ".join(files), "; ".join(parts) or "not run", "(beyond the paper)",
                 _verdict(ok), beyond=True)  # fmt: skip


def _model_free_at_best_code(data: _Data) -> Claim:
    """Issue 22's target over AWGN: a model-free column of the crossing figure whose gap to
    BEST FOUND CODE (ML) at BLER 1e-2 is within :data:`BEST_CODE_GAP_DB` at the upper end of
    its 95% interval (``Data/ch_coding_crossings.csv``)."""
    (spec,) = REGISTRY["ch_coding_crossing"].csvs
    model_free = [c.name for c in spec.columns if c.kind.startswith("A2C")]
    name = (f"A model-free code within {BEST_CODE_GAP_DB:g} dB of {REFERENCE_COLUMN} at BLER "
            f"{spec.crossing_bler:g} (AWGN, the gap's 95% interval)")  # fmt: skip
    path = data.dir / CROSSINGS_FILE
    try:
        rows = {r.COLUMN: r for r in read_crossings(path)}
    except FileNotFoundError:
        rows = {}
    except (OSError, ValueError) as e:
        data.on_note(f"{path} is unreadable ({e}): its claim is NOT RUN")
        rows = {}
    ref = rows.get(REFERENCE_COLUMN)
    parts, ok = [], []
    for col in model_free:
        r = rows.get(col)
        if r is None or ref is None:
            continue
        parts.append(f"{col} {r.SNR_DB:.3f} dB, gap {r.GAP_TO_BEST_DB:+.3f} "
                     f"[{r.GAP_CI95_LO:+.3f}, {r.GAP_CI95_HI:+.3f}]")  # fmt: skip
        ok.append(math.isfinite(r.GAP_CI95_HI) and r.GAP_CI95_HI <= BEST_CODE_GAP_DB)
    if parts:
        parts.insert(0, f"{REFERENCE_COLUMN} {ref.SNR_DB:.3f} dB")
    # one model-free code is enough: the others are the budgets it is compared with
    status = NOT_RUN if not ok else PASS if any(ok) else FAIL
    return Claim(name, CROSSINGS_FILE, "; ".join(parts) or "not run", "(beyond the paper)",
                 status, beyond=True)  # fmt: skip


#: "within 5%": the issue's tolerance for strong baselines and for the noiseless joint agents.
WITHIN = 0.05


def _grid_beyond(data: _Data) -> list[Claim]:
    """Baselines at full strength, and the joint agents at p_e = 0 against LB (bsc, delta = 0)."""
    t = data.table("bsc_grid_world.csv")
    sep_name = "HAMMING (HC/RC) within 5% of OPT (HC/RC) at every p_e (strong baselines)"
    lb_name = "BINARY within 5% of LB at p_e = 0"
    if t is None:
        return [Claim(n, "bsc_grid_world.csv", "not run", "(beyond the paper)", NOT_RUN, True)
                for n in (sep_name, lb_name)]  # fmt: skip
    xs, cols = t
    out = []
    worst, ok = [], []
    for m in ("HC", "RC"):
        h, o = cols.get(f"HAMMING ({m})"), cols.get(f"OPT ({m})")
        if h and o:
            r = max(a / b - 1 for a, b in zip(h, o, strict=True) if math.isfinite(a))
            worst.append(f"{m}: worst {100 * r:+.1f}%")
            ok.append(r <= WITHIN)
    out.append(Claim(sep_name, "bsc_grid_world.csv", "; ".join(worst) or "not run",
                     "(beyond the paper)", _verdict(ok), True))  # fmt: skip
    b, lb = cols.get("BINARY"), cols.get("LB")
    if b and lb and 0.0 in xs and math.isfinite(b[xs.index(0.0)]):
        i = xs.index(0.0)
        r = b[i] / lb[i] - 1
        out.append(Claim(lb_name, "bsc_grid_world.csv", f"{b[i]:.3f} vs LB {lb[i]:.3f} "
                         f"({100 * r:+.1f}%)", "(beyond the paper)",
                         PASS if r <= WITHIN else FAIL, True))  # fmt: skip
    else:
        out.append(Claim(lb_name, "bsc_grid_world.csv", "not run", "(beyond the paper)",
                         NOT_RUN, True))  # fmt: skip
    return out


# ------------------------------------------------- issue 21's targets for the joint learners
#: "within 2% of LB" and "within 3% of HAMMING (HC)": issue 21's tolerances.
LB_WITHIN, HC_WITHIN = 0.02, 0.03


def _rows(xs: list[float], keep: Callable[[float], bool]) -> list[int]:
    return [i for i, x in enumerate(xs) if keep(x)]


class _Pair(NamedTuple):
    """One x of a target's check: the two columns' values and the 95% half-width of their
    difference, ``paired`` when it is the t-interval of the seed-by-seed differences."""

    x: float
    a: float
    b: float
    h: float
    paired: bool


def _pairs(data: _Data, file: str, a: str, b: str, keep: Callable[[float], bool],
           other: str | None = None) -> list[_Pair] | None:  # fmt: skip
    """The :class:`_Pair` of ``a`` and ``b`` at the rows ``keep`` where both are finite;
    column ``b`` is read from ``other`` (a second CSV of the same x grid) when given. None if a
    CSV or column is missing.

    The half-width of ``a - b`` is the paired one (:func:`_paired_half_width`) where the CSV's
    seed table has the seeds behind both values, else the two half-widths' root sum of
    squares, which ignores that a seed's columns share its evaluation episodes."""
    ta, tb = data.table(file), data.table(other or file)
    if ta is None or tb is None or a not in ta[1] or b not in tb[1] or ta[0] != tb[0]:
        return None
    xs, ca, cb = ta[0], ta[1], tb[1]
    zero = [0.0] * len(xs)
    ha, hb = ca.get(a + "_CI95", zero), cb.get(b + "_CI95", zero)
    seeds = data.seed_rows(file) if other is None else None
    out = []
    for i in _rows(xs, keep):
        va, vb = ca[a][i], cb[b][i]
        if math.isfinite(va) and math.isfinite(vb):
            h = _paired_half_width(seeds, a, b, xs[i], va, vb) if seeds else None
            if h is not None:
                out.append(_Pair(xs[i], va, vb, h, True))
                continue
            h = math.hypot(ha[i], hb[i]) if math.isfinite(ha[i] + hb[i]) else 0.0
            out.append(_Pair(xs[i], va, vb, h, False))
    return out


#: how close (relative) a seed table's mean must be to the CSV's value to be the seeds behind
#: it: both are written to 6 significant digits.
_SEED_MEAN_RTOL = 1e-4


def _paired_half_width(rows: list[SeedRow], a: str, b: str, x: float, va: float,
                       vb: float) -> float | None:  # fmt: skip
    """The t-distribution 95% half-width across seeds of ``a - b`` at ``x``, paired by seed,
    when the seed table ``rows`` has the same two or more seeds for both columns there and
    their means are the CSV's values ``va``, ``vb`` (else None: the CSV holds other seeds than
    the table, for example a rerun of one seed into a folder that had three)."""
    per = {c: {r.seed: r.value for r in rows if r.column == c and r.x == x} for c in (a, b)}
    if len(per[a]) < 2 or per[a].keys() != per[b].keys():
        return None
    for c, v in ((a, va), (b, vb)):
        mean = sum(per[c].values()) / len(per[c])
        if not math.isclose(mean, v, rel_tol=_SEED_MEAN_RTOL, abs_tol=1e-9):
            return None
    half = seed_mean_ci([per[a][s] - per[b][s] for s in sorted(per[a])])[1]
    return half if math.isfinite(half) else None


#: the pass rules of the issue-21 targets, as the report states them.
_NO_WORSE = "above by at most the 95% half-width of the difference"
_BELOW = "below beyond the 95% half-width of the difference"
#: how that half-width is computed, said once under the report's table.
INTERVAL_NOTE = (
    "The 95% half-width of a difference between two columns (issue 21's targets) is the "
    "t-interval across seeds of their seed-by-seed differences where `Data/<name>_seeds.csv` "
    "has the same two or more seeds of both (a seed's columns share its evaluation episodes), "
    "else the root sum of squares of the two columns' half-widths."
)


def _target(name: str, files: str, checks: list[tuple[str, list | None]], test,
            rule: str) -> Claim:  # fmt: skip
    """One issue-21 target: ``test(a, b, h) -> bool`` at every pair of every check that ran;
    the failing x values are named."""
    parts, ok = [], []
    for panel, pairs in checks:
        if not pairs:
            continue
        # two decimals: bn_grid_world's x values are expected SNRs such as 4.7715 dB
        bad = [f"{round(p.x, 2):g}" for p in pairs if not test(p.a, p.b, p.h)]
        ok.extend(test(p.a, p.b, p.h) for p in pairs)
        mean = sum(p.a / p.b - 1 for p in pairs) / len(pairs)
        paired = sum(p.paired for p in pairs) if rule in (_NO_WORSE, _BELOW) else 0
        parts.append(f"{panel}: {100 * mean:+.1f}% on average"
                     + (f", fails at {', '.join(bad)}" if bad else "")
                     + (f", {paired} of {len(pairs)} intervals paired by seed" if paired
                        else ""))  # fmt: skip
    return Claim(name, files, "; ".join(parts) + f" (to pass: {rule})" if parts else "not run",
                 "(issue 21 target, beyond the paper)", _verdict(ok), True)  # fmt: skip


def _no_t_max(data: _Data, claim: Claim, hits: list | None = None) -> Claim:
    """``claim`` that also fails where a paper joint column's point (any figure of
    ``OUT/runs``) had greedy episodes at t_max, or the points ``hits`` of
    :meth:`_Data.episodes_at_t_max` where given, naming them; unchanged where there are none."""
    if hits is None:
        hits = data.episodes_at_t_max()
    if not hits or claim.status == NOT_RUN:
        return claim
    named = ", ".join(f"{col} {file} x = {x:g} ({n})" for file, col, x, n in hits)
    return replace(claim, ours=f"{claim.ours}; episodes at t_max: {named}", status=FAIL)


_BSC = "bsc_grid_world.csv"
_SOFT_HC = "HAMMING (HC, SOFT)"
_AWGN, _AWGN_NOISY = "awgn_grid_world.csv", "awgn_grid_world_noisy.csv"
_MID = lambda x: 0.05 <= x <= 0.2 + 1e-9  # noqa: E731


def _noisy_twin(name: str) -> str:
    """bsc_grid_world's delta = 0.05 column of a delta = 0 one: ``BINARY`` -> ``BINARY_NOISY``,
    ``HAMMING (HC)`` -> ``HAMMING_NOISY (HC)``, ``BINARY (CTDE, ...)`` -> ``BINARY_NOISY (CTDE,
    ...)`` (the registry's ``_NOISY`` suffix goes on the first word)."""
    head, sep, tail = name.partition(" ")
    return f"{head}_NOISY{sep}{tail}"


def _bsc_panels(data: _Data, col: str, base: str, keep: Callable[[float], bool]):
    """``(panel, pairs)`` of ``col`` against ``base`` in both panels of bsc_grid_world.csv, the
    delta = 0.05 one through the columns' ``_NOISY`` twins (skipped where a run lacks them)."""
    return [("δ=0", _pairs(data, _BSC, col, base, keep)),
            ("δ=0.05", _pairs(data, _BSC, _noisy_twin(col), _noisy_twin(base), keep))]  # fmt: skip


def _bsc_targets(data: _Data, col: str) -> list[Claim]:
    """Issue 21's three BSC targets at p_e 0.05-0.2 and above for the learned column ``col`` of
    bsc_grid_world.csv (delta = 0) and its delta = 0.05 twin, where the run has it."""
    return [
        _target(f"{col} no worse than HAMMING (RC) at p_e 0.05-0.2", _BSC,
                _bsc_panels(data, col, "HAMMING (RC)", _MID),
                lambda a, b, h: a - b <= h, _NO_WORSE),
        _target(f"{col} within 3% of HAMMING (HC) at p_e 0.05-0.2", _BSC,
                _bsc_panels(data, col, "HAMMING (HC)", _MID),
                lambda a, b, h: a <= (1 + HC_WITHIN) * b, f"{col} / HAMMING (HC) - 1 <= 3%"),
        _target(f"{col} below OPT (HC) at p_e >= 0.15", _BSC,
                _bsc_panels(data, col, "OPT (HC)", lambda x: x >= 0.15 - 1e-9),
                lambda a, b, h: b - a > h, _BELOW),
    ]  # fmt: skip


def _below_hamming_awgn(data: _Data, col: str, base: str = "HAMMING (HC)") -> Claim:
    """Issue 21's "below HAMMING (HC) at 0 and 3 dB" for ``col`` in both awgn_grid_world
    panels; with ``base="HAMMING (HC, SOFT)"`` the same test against our soft-decision
    separation (beyond the issue: whether the team beats separation with an ML decoder)."""
    low = lambda x: x in (0.0, 3.0)  # noqa: E731
    claim = _target(f"{col} below {base} at 0 and 3 dB (AWGN)", f"{_AWGN}, {_AWGN_NOISY}",
                    [(f, _pairs(data, f, col, base, low)) for f in (_AWGN, _AWGN_NOISY)],
                    lambda a, b, h: b - a > h, _BELOW)  # fmt: skip
    if base == "HAMMING (HC)":
        return claim
    return replace(claim, paper="(beyond the paper and issue 21: separation with ML decoding)")


#: bn_grid_world's four panels (p_b = 0.1 and 0.2, delta = 0 and 0.05) and bw_affec's M = 10 CSV.
_BN = tuple(f"bn_grid_world{n}_{p}.csv" for p in ("p01", "p02") for n in ("", "_noisy"))
_M10 = "awgn_grid_world_m10.csv"


def _bursty_no_worse(data: _Data, col: str) -> Claim:
    """Issue 21's bursty-noise target for ``col``: no worse than HAMMING (HC) at every SNR of
    every bn_grid_world panel."""
    return _target(f"{col} no worse than HAMMING (HC) at every SNR (bursty noise)", ", ".join(_BN),
                   [(f, _pairs(data, f, col, "HAMMING (HC)", lambda x: True)) for f in _BN],
                   lambda a, b, h: a - b <= h, _NO_WORSE)  # fmt: skip


def _m10_below_m7(data: _Data, col: str) -> Claim:
    """Issue 21's bandwidth target for ``col``: with M = 10 (awgn_grid_world_m10.csv) below the
    same column with M = 7 (awgn_grid_world.csv) at 0 and 3 dB."""
    low = lambda x: x in (0.0, 3.0)  # noqa: E731
    return _target(f"{col} with M = 10 below M = 7 at 0 and 3 dB", f"{_M10}, {_AWGN}",
                   [("M=10 vs M=7", _pairs(data, _M10, col, col, low, other=_AWGN))],
                   lambda a, b, h: b - a > h, _BELOW)  # fmt: skip


def _joint_targets(data: _Data) -> list[Claim]:
    """Issue 21's targets for the joint columns at ``default`` (both agents learning)."""
    bsc, awgn = _BSC, _AWGN
    return [
        _no_t_max(data, _target(
            "BINARY within 2% of LB at p_e = 0 and at SNR >= 15 dB; no episode at t_max",
            f"{bsc}, {awgn}",
            [("BSC", _pairs(data, bsc, "BINARY", "LB", lambda x: x == 0.0)),
             ("BSC δ=0.05", _pairs(data, bsc, "BINARY_NOISY", "LB_NOISY", lambda x: x == 0.0)),
             ("AWGN", _pairs(data, awgn, "BINARY", "LB", lambda x: x >= 15.0))],
            lambda a, b, h: a <= (1 + LB_WITHIN) * b, "BINARY / LB - 1 <= 2%")),
        *_bsc_targets(data, "BINARY"),
        _below_hamming_awgn(data, "BINARY"),
        _below_hamming_awgn(data, "BINARY", _SOFT_HC),
        _bursty_no_worse(data, "BINARY"),
        _m10_below_m7(data, "BINARY"),
        _real_no_worse(data, "REAL", "BINARY"),
    ]  # fmt: skip


def _real_no_worse(data: _Data, real: str, binary: str) -> Claim:
    """Issue 21's "REAL no worse than BINARY at 0 and 3 dB" for the columns ``real`` and
    ``binary`` (the paper's, or an opt-in recipe's REAL and BINARY) in both awgn_grid_world
    panels."""
    low = lambda x: x in (0.0, 3.0)  # noqa: E731
    return _target(f"{real} no worse than {binary} at 0 and 3 dB", f"{_AWGN}, {_AWGN_NOISY}",
                   [(f, _pairs(data, f, real, binary, low)) for f in (_AWGN, _AWGN_NOISY)],
                   lambda a, b, h: a - b <= h, _NO_WORSE)  # fmt: skip


#: the opt-in columns in which both agents learn (the scout too, from random), beyond the
#: paper's recipe: issue 21's BSC targets are checked for each one that a run has.
_LEARNED_OPT_IN_KINDS = frozenset(
    name for name, k in JOINT_KINDS.items()
    if k.scout_recipe != "hamming" and name not in _PAPER_JOINT_KINDS
)  # fmt: skip


def _learned_opt_in_columns(data: _Data, figure: str, files: tuple[str, ...]) -> list[str]:
    """The learned opt-in columns of ``figure``'s first CSV (delta = 0) that are in one of
    OUT's ``files``, by name or (bsc_grid_world.csv) by their delta = 0.05 twin, in the
    registry's order."""
    tables = [t for t in map(data.table, files) if t is not None]
    if not tables:
        return []
    first = REGISTRY[figure].csvs[0]
    return [c.name for c in first.columns
            if c.kind in _LEARNED_OPT_IN_KINDS and not c.delta
            and any(c.name in t[1] or _noisy_twin(c.name) in t[1] for t in tables)]  # fmt: skip


def _awgn_targets(data: _Data, col: str, at_t_max: list) -> list[Claim]:
    """Issue 21's AWGN targets, as BINARY's, for the learned opt-in column ``col`` of
    awgn_grid_world: within 2% of LB at SNR >= 15 dB with no greedy episode at t_max (of the
    points ``at_t_max`` of :meth:`_Data.episodes_at_t_max`, those of its awgn CSVs), and below
    HAMMING (HC) at 0 and 3 dB in both panels."""
    lb = _target(f"{col} within 2% of LB at SNR >= 15 dB; no episode at t_max (AWGN)", _AWGN,
                 [("AWGN", _pairs(data, _AWGN, col, "LB", lambda x: x >= 15.0))],
                 lambda a, b, h: a <= (1 + LB_WITHIN) * b, f"{col} / LB - 1 <= 2%")  # fmt: skip
    mine = [h for h in at_t_max if h[1] == col and h[0] in (_AWGN, _AWGN_NOISY)]
    return [_no_t_max(data, lb, mine), _below_hamming_awgn(data, col),
            _below_hamming_awgn(data, col, _SOFT_HC)]  # fmt: skip


def _opt_in_targets(data: _Data) -> list[Claim]:
    """Issue 21's BSC targets for every learned opt-in column of bsc_grid_world that the run
    has, then its AWGN targets for every one of awgn_grid_world, its bursty-noise target for
    every one of bn_grid_world and its M = 10 target for every one of bw_affec's M = 10 CSV
    (none if it has none, so that the paper's claims keep their numbers)."""
    out = []
    bsc = _learned_opt_in_columns(data, "bsc_grid_world", (_BSC,))
    awgn = _learned_opt_in_columns(data, "awgn_grid_world", (_AWGN, _AWGN_NOISY))
    bn = _learned_opt_in_columns(data, "bn_grid_world", _BN)
    m10 = _learned_opt_in_columns(data, "bw_affec", (_M10,))
    at_t_max = data.episodes_at_t_max(_LEARNED_OPT_IN_KINDS) if bsc or awgn else []
    for col in bsc:
        lb = _target(f"{col} within 2% of LB at p_e = 0; no episode at t_max", _BSC,
                     [("BSC" if panel == "δ=0" else f"BSC {panel}", pairs) for panel, pairs
                      in _bsc_panels(data, col, "LB", lambda x: x == 0.0)],
                     lambda a, b, h: a <= (1 + LB_WITHIN) * b, f"{col} / LB - 1 <= 2%")  # fmt: skip
        mine = [h for h in at_t_max if h[1] in (col, _noisy_twin(col)) and h[0] == _BSC]
        out += [_no_t_max(data, lb, mine), *_bsc_targets(data, col)]
    for col in awgn:
        out += _awgn_targets(data, col, at_t_max)
        twin = col.replace("REAL", "BINARY", 1)
        if col.startswith("REAL (") and twin in awgn:  # the same recipe with each guide
            out.append(_real_no_worse(data, col, twin))
    out += [_bursty_no_worse(data, col) for col in bn]
    out += [_m10_below_m7(data, col) for col in m10]
    return out


def evaluate_claims(out: str | Path, on_note: Callable[[str], None] | None = None) -> list[Claim]:
    """Check the paper's claims (and ours) against the CSVs of ``out``; a CSV that is there
    but unreadable (garbage, truncated) is reported with ``on_note(line)`` and counts as not
    run."""
    out = Path(out)
    data = _Data(out, on_note)
    checks: list[Callable[[], list[Claim]]] = [
        lambda: [_joint_beats_separate(data, "bsc", "the BSC")],
        lambda: [_joint_beats_separate(data, "awgn", "AWGN")],
        lambda: [_joint_beats_separate(data, "bn", "bursty noise")],
        lambda: _real_vs_bpsk(data),
        lambda: _real_max_vs_bpsk(data),
        lambda: [_bursty_gap(data)],
        lambda: [_bandwidth(data)],
        lambda: _gain_claims(data),
        lambda: [_convergence(data)],
        lambda: [_timing(out)],
        lambda: _beyond(data),
        lambda: _grid_beyond(data),
        lambda: _joint_targets(data),
        lambda: [
            _bn_target(data, col) for col in ("A2C", "A2C (PER SNR)", "A2C (PER SNR, 5X EPISODES)")
        ],
        lambda: [_model_free_at_best_code(data)],
        lambda: _opt_in_targets(data),
    ]
    return [c for check in checks for c in check()]


def _md(text: str) -> str:
    return text.replace("|", "\\|")


def _table(claims: list[Claim]) -> list[str]:
    lines = ["| # | Claim | Data | Ours | Paper | Status |", "|---|---|---|---|---|---|"]
    for i, c in enumerate(claims, 1):
        cells = (c.claim, c.data, c.ours, c.paper, f"**{c.status}**")
        lines.append(f"| {i} | " + " | ".join(_md(x) for x in cells) + " |")
    return lines


def _figures(out: Path) -> list[Path]:
    """The PNGs of ``OUT/figures``, registry order first, then any others by name."""
    pngs = {p.stem: p for p in sorted((out / "figures").glob("*.png"))}
    ordered = [pngs.pop(name) for name in REGISTRY if name in pngs]
    return ordered + list(pngs.values())


def write_report(
    out: str | Path, on_note: Callable[[str], None] | None = None
) -> tuple[Path, list[Claim]]:
    """Write ``OUT/REPORT.md`` (atomically); returns its path and the claims (``on_note``: as
    :func:`evaluate_claims`).

    Raises:
        UsageError: ``out`` is not a folder.
    """
    from effcomm.errors import UsageError

    out = Path(out)
    if not out.is_dir():
        raise UsageError(f"{out} is not a folder (the --out of a reproduction)")
    claims = evaluate_claims(out, on_note)
    paper = [c for c in claims if not c.beyond]
    ours = [c for c in claims if c.beyond]
    counts = ", ".join(f"{sum(c.status == s for c in paper)} {s}" for s in (PASS, FAIL, NOT_RUN))
    lines = [
        "# Reproduction report",
        "",
        f"Folder `{out}`, written {time.strftime('%Y-%m-%d %H:%M:%S %Z')} by `effcomm report`.",
        "",
        "## The paper's claims",
        "",
        f"{counts}. Each check compares point estimates averaged over the x grid (see "
        "`effcomm.experiments.report` for the exact rule of each row); NOT RUN means a CSV or "
        "column it needs is missing from `Data/`.",
        "",
        *_table(paper),
        "",
        "## Beyond the paper",
        "",
        *_table(ours),
        "",
        INTERVAL_NOTE,
        "",
        "## Figures",
        "",
    ]
    figures = _figures(out)
    for png in figures:
        lines += [f"### {png.stem}", "", f"![{png.stem}]({png.relative_to(out).as_posix()})", ""]
    if not figures:
        lines += ["No figure in `figures/` yet.", ""]
    text = "\n".join(lines)
    path = atomic_write(out / REPORT_FILE, lambda tmp: tmp.write_text(text))
    return path, claims

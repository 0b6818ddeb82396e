"""The figure registry: the reproduction contract of docs/design.md as data.

Each figure of the paper writes one or more CSV files under ``OUT/Data`` with the paper's file and
column names (the x column first, extra columns of our own after the paper's, 95% half-widths as
``<COLUMN>_CI95`` last) and one PNG under ``OUT/figures``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

__all__ = [
    "CROSSING_BLER",
    "CROSSING_EPISODES_FACTOR",
    "CROSSING_TRAIN_SNR_DB",
    "EXACT_KINDS",
    "JOINT_KINDS",
    "REGISTRY",
    "ROW_KINDS",
    "SEPARATION_KINDS",
    "ColumnSpec",
    "CsvSpec",
    "FigureSpec",
    "JointKind",
]


@dataclass(frozen=True)
class ColumnSpec:
    """One CSV column.

    Attributes:
        name: the column name in the CSV (the paper's).
        kind: how it is computed: "LB", "OPT", "HAMMING", "HAMMING_SOFT", or a learned scheme.
        mapping: "HC" or "RC" for the Hamming-based grid-world schemes.
        delta: transition noise of this column, where it differs from the CSV's (the *_NOISY
            columns of bsc_grid_world.csv).
        extra: True for our columns beyond the paper's (written after them).
        opt_in: True for a column computed only when named (``--columns``), never by default:
            its training costs far more than the fidelity's budget of the figure.
        split_rows: True to train each row as its own task rather than all rows as one: a
            one-member ensemble (joint-learning kinds), or a code trained at the row's SNR
            (the (PER SNR) channel-coding kinds). ``--jobs`` workers and Ray nodes then share
            the column, and an interrupted run keeps the rows it finished.
        label: the legend text, as in the paper.
        seed_name: the column whose name seeds this one's training, where it differs from
            ``name``: a recipe column shares the seed of the paper's column it varies (common
            random numbers), and a renamed column keeps its archived points' seeds.
    """

    name: str
    kind: str
    label: str
    mapping: str | None = None
    delta: float | None = None
    extra: bool = False
    opt_in: bool = False
    split_rows: bool = False
    seed_name: str | None = None


@dataclass(frozen=True)
class CsvSpec:
    """One CSV file: its x column, its points and the setting they share.

    Attributes:
        file: file name under ``OUT/Data``.
        x: the x column name ("PE", "SNR" or "Step").
        problem: "grid" (guided robot, average steps) or "coding" (BLER).
        channel: "bsc", "awgn" or "bn".
        points: the channel parameter of each row: p_e for BSC, SNR (dB) for AWGN, and for BN
            the low-noise-state SNR (grid world) or the expected SNR (channel coding).
        delta: transition noise of the grid world.
        M: channel uses per message.
        p_b: burst probability of the BN channel (the stationary P(high)).
        panel: title of this CSV's panel in the figure.
        time_scale: when the BN channel's burst state advances, per channel ``"use"`` (the
            paper's) or per ``"message"`` (:data:`~effcomm.channels.burst.TIME_SCALES`).
        p_hh: None for the paper's chain (``p_lh = p_hh = p_b``), else the P(high -> high) of a
            Gilbert-Elliott chain with memory and stationary P(high) ``p_b``.
        crossing_bler: None, or the target BLER of a crossing CSV: its points are fine SNR steps
            around that BLER, every point measured on exactly the fidelity's
            ``bler_max_blocks`` blocks (no stop at ``bler_max_errors``), and the SNR at which
            each column crosses it goes to ``Data/ch_coding_crossings.csv``
            (:mod:`effcomm.experiments.crossings`).
    """

    file: str
    x: str
    problem: str
    channel: str
    points: tuple[float, ...]
    columns: tuple[ColumnSpec, ...]
    delta: float = 0.0
    M: int = 7
    p_b: float = 0.0
    panel: str = ""
    time_scale: str = "use"
    p_hh: float | None = None
    crossing_bler: float | None = None


@dataclass(frozen=True)
class FigureSpec:
    """A figure of the paper: its label (without ``fig:``), caption and CSV files.

    ``opt_in``: a figure of ours beyond the paper's (a variant of one of its figures), computed
    only when named, never by ``reproduce all``.
    """

    name: str
    caption: str
    csvs: tuple[CsvSpec, ...] = field(default_factory=tuple)
    opt_in: bool = False
    #: a figure with no CSV of its own, drawn after ``draws_from``'s sweep from its runs in the
    #: same OUT by ``drawer`` ("module:function", called as ``f(out, fidelity, seed, device)``
    #: and returning an object with ``png_path`` and ``notes``).
    draws_from: str | None = None
    drawer: str | None = None

    def columns(self) -> list[ColumnSpec]:
        """The distinct columns over the figure's CSV files, in order of first appearance."""
        seen: dict[str, ColumnSpec] = {}
        for csv in self.csvs:
            for col in csv.columns:
                seen.setdefault(col.name, col)
        return list(seen.values())


_PE = tuple(np.round(np.arange(0.0, 0.301, 0.05), 2).tolist())
_SNR_GRID = (0.0, 3.0, 6.0, 9.0, 12.0, 15.0, 18.0, 21.0, 23.0)
_SNR_CODING = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)
_NOISY = 0.05


def _learned(name: str, label: str, delta: float | None = None) -> ColumnSpec:
    return ColumnSpec(name, name.split("_")[0].split(" ")[0], label, delta=delta)


_JOINT_BIN = "Joint learning and communication (BPSK, $M=7$)"
_JOINT_REAL = "Joint learning and communication (Real, $M=7$)"
_HAMMING_SCOUT = ": fixed Hamming scout"
_CTDE = ": centrally trained scout"
_CURRICULUM = ", noise curriculum"
_ALTERNATING = ": centrally trained fast scout, alternating phases"
_WARM_UP = ": scout warm-up"
_JOINT_REAL_MAX = f"{_JOINT_REAL}: max target, 256-256 critic{_HAMMING_SCOUT}"
_SEP = "Separate learning and communication / {}"
_SOFT = ", soft-decision ML decoding"
_OPT = "Optimal actions with Hamming code / {}"
_LB = "Optimal actions without noise"

#: Column kinds computed row by row (each row an independent task).
ROW_KINDS = frozenset(
    {"LB", "OPT", "HAMMING", "HAMMING_SOFT", "BEST_CODE_ML", "SP59", "NORMAL_APPROX"}
)
#: Kinds that are computed exactly (no Monte Carlo, so no ``_CI95`` column).
EXACT_KINDS = frozenset({"LB", "SP59", "NORMAL_APPROX"})
#: The grid world's separation kinds: the noiseless DQN's moves sent with Hamming(7,4),
#: decoded from hard decisions (the paper's HAMMING (HC / RC)) or by ML (our HAMMING (HC, SOFT)).
SEPARATION_KINDS = frozenset({"HAMMING_DQN", "HAMMING_SOFT_DQN"})


class JointKind(NamedTuple):
    """How a joint-learning column trains: ``default_joint_config``'s arguments."""

    guide: str
    #: a ``REAL_RECIPES`` key.
    real_recipe: str
    #: a ``SCOUT_RECIPES`` key.
    scout_recipe: str
    #: ``JointConfig.noise_curriculum`` (0: the paper's fixed channel).
    noise_curriculum: float = 0.0
    #: ``JointConfig.scout_updates`` (1: the paper's one scout step per guide step).
    scout_updates: int = 1
    #: ``JointConfig.alternation_rounds`` (0: no alternating phases, the paper).
    alternation_rounds: int = 0


#: column kind -> :class:`JointKind` of the joint-learning columns. The paper's (BINARY, REAL)
#: train both agents as the paper does; the others are opt-in, beyond the paper
#: (docs/design.md): the ``_WU`` kinds freeze the scout for a warm-up, the ``_HS`` kinds and
#: REAL_MAX keep the scout a fixed Hamming decoder, and the ``_CTDE`` kinds train the scout
#: centrally, one of them on a noise curriculum, one with a fast scout (four scout steps per
#: guide step) and then alternating guide-only and scout-only phases.
JOINT_KINDS: dict[str, JointKind] = {
    "BINARY": JointKind("binary", "paper-ddpg", "learning"),
    "REAL": JointKind("real", "paper-ddpg", "learning"),
    "BINARY_WU": JointKind("binary", "paper-ddpg", "warm-up"),
    "REAL_WU": JointKind("real", "paper-ddpg", "warm-up"),
    "BINARY_HS": JointKind("binary", "paper-ddpg", "hamming"),
    "REAL_HS": JointKind("real", "paper-ddpg", "hamming"),
    "REAL_MAX": JointKind("real", "max-target", "hamming"),
    "BINARY_CTDE": JointKind("binary", "paper-ddpg", "ctde"),
    # the curriculum's half of the budget, as measured (studies/joint_schedules.py curr0.5)
    "BINARY_CTDE_CURR": JointKind("binary", "paper-ddpg", "ctde", noise_curriculum=0.5),
    # as measured (studies/README.md, "From a learned team to a better one"): 9 phases on
    # 140% more env steps
    "BINARY_CTDE_FAST_ALT": JointKind(
        "binary", "paper-ddpg", "ctde", scout_updates=4, alternation_rounds=4
    ),
    # the same recipe for the paper's REAL guide (DDPG), not yet measured at `default`
    "REAL_CTDE_FAST_ALT": JointKind(
        "real", "paper-ddpg", "ctde", scout_updates=4, alternation_rounds=4
    ),
}


def _hamming_scout(col: ColumnSpec) -> ColumnSpec:
    """The opt-in ``NAME (HAMMING SCOUT)`` column of a paper joint column: the same guide, a
    fixed Hamming-decoding scout, seeded as the paper's column."""
    return replace(col, name=f"{col.name} (HAMMING SCOUT)", kind=f"{col.kind}_HS",
                   label=col.label + _HAMMING_SCOUT, extra=True, opt_in=True,
                   seed_name=col.name)  # fmt: skip


def _warm_up(col: ColumnSpec) -> ColumnSpec:
    """The opt-in ``NAME (SCOUT WARM-UP)`` column of a paper joint column: the paper's recipe
    with the scout frozen for its member's first episodes (the fidelity's
    ``scout_delay_episodes``), seeded as the paper's column."""
    return replace(col, name=f"{col.name} (SCOUT WARM-UP)", kind=f"{col.kind}_WU",
                   label=col.label + _WARM_UP, extra=True, opt_in=True,
                   seed_name=col.name)  # fmt: skip


def _ctde(col: ColumnSpec, variant: str = "") -> ColumnSpec:
    """An opt-in centrally trained scout's column of the paper's joint column ``col``:
    ``NAME (CTDE)``, ``NAME (CTDE, NOISE CURRICULUM)`` (``variant="curriculum"``) or
    ``NAME (CTDE, FAST SCOUT, ALTERNATING)`` (``"alternating"``, BINARY or REAL); seeded as
    ``col``."""
    what, kind, label = ("CTDE", "_CTDE", _CTDE)
    if variant == "curriculum":
        what, kind, label = f"{what}, NOISE CURRICULUM", f"{kind}_CURR", label + _CURRICULUM
    elif variant == "alternating":
        what, kind, label = f"{what}, FAST SCOUT, ALTERNATING", f"{kind}_FAST_ALT", _ALTERNATING
    elif variant:
        raise ValueError(f"variant must be '', 'curriculum' or 'alternating', got {variant!r}")
    return replace(col, name=f"{col.name} ({what})", kind=col.kind + kind,
                   label=col.label + label, extra=True, opt_in=True,
                   seed_name=col.name)  # fmt: skip


def _joint_columns(real: bool, delta: float | None = None, suffix: str = "",
                   real_max: bool = False, ctde: bool = False, warm_up: bool = False,
                   alternating: bool = False) -> list[ColumnSpec]:  # fmt: skip
    """The paper's joint columns, then their opt-in HAMMING SCOUT columns (with ``real_max``,
    the opt-in REAL (MAX TARGET, HAMMING SCOUT); with ``ctde``, BINARY's three opt-in CTDE
    ones; with ``alternating`` alone, only BINARY's and REAL's (CTDE, FAST SCOUT,
    ALTERNATING); with ``warm_up``, the opt-in SCOUT WARM-UP ones)."""
    paper = [_learned(f"BINARY{suffix}", _JOINT_BIN, delta)]
    if real:
        paper.append(_learned("REAL", _JOINT_REAL, delta))
    cols = [*paper, *map(_hamming_scout, paper)]
    if warm_up:
        cols += map(_warm_up, paper)
    if ctde:
        cols += [_ctde(paper[0]), _ctde(paper[0], "curriculum"), _ctde(paper[0], "alternating")]
    elif alternating:
        cols += [_ctde(col, "alternating") for col in paper]
    if real_max:  # beyond the paper, opt-in: 13-15x BINARY's training time, a task per SNR
        cols.append(ColumnSpec("REAL (MAX TARGET, HAMMING SCOUT)", "REAL_MAX", _JOINT_REAL_MAX,
                               delta=delta, extra=True, opt_in=True, split_rows=True,
                               seed_name="REAL (MAX TARGET)"))  # fmt: skip
    return cols


def _grid_columns(
    real: bool, lb: bool, delta: float | None = None, suffix: str = "", real_max: bool = False,
    ctde: bool = False, warm_up: bool = False, alternating: bool = False, soft: bool = False,
) -> list:  # fmt: skip
    """A grid-world CSV's columns: the joint ones (:func:`_joint_columns`), HAMMING (HC / RC),
    with ``soft`` our HAMMING (HC, SOFT) (real channel outputs only), OPT (HC / RC), LB."""
    cols = _joint_columns(real, delta, suffix, real_max, ctde, warm_up, alternating)
    for m in ("HC", "RC"):
        name = f"HAMMING{suffix} ({m})"
        cols.append(ColumnSpec(name, "HAMMING_DQN", _SEP.format(m), m, delta))
    if soft:  # beyond the paper: the same guide, the scout decoding by ML (it knows the channel)
        cols.append(ColumnSpec(f"HAMMING{suffix} (HC, SOFT)", "HAMMING_SOFT_DQN",
                               _SEP.format("HC") + _SOFT, "HC", delta, extra=True))  # fmt: skip
    for m in ("HC", "RC"):
        cols.append(ColumnSpec(f"OPT{suffix} ({m})", "OPT", _OPT.format(m), m, delta))
    if lb:
        cols.append(ColumnSpec(f"LB{suffix}", "LB", _LB, delta=delta))
    return cols


def _bsc_columns() -> tuple[ColumnSpec, ...]:
    cols = _grid_columns(real=False, lb=True, ctde=True, warm_up=True)
    noisy = _grid_columns(real=False, lb=False, delta=_NOISY, suffix="_NOISY", ctde=True,
                          warm_up=True)  # fmt: skip
    lb_noisy = ColumnSpec("LB_NOISY", "LB", _LB, delta=_NOISY, extra=True)
    return (*cols, *noisy, lb_noisy)


def _coding_learned(per_snr: bool = False) -> tuple[ColumnSpec, ...]:
    """The learned columns; ``per_snr`` adds the opt-in (PER SNR) columns (SNR-grid CSVs)."""
    cols = (
        ColumnSpec("DDPG", "DDPG", "DDPG"),
        ColumnSpec("REINFORCE", "REINFORCE", "REINFORCE"),
        ColumnSpec("A2C", "A2C", "Actor-Critic"),
        ColumnSpec("AE (KNOWN CHANNEL)", "AE", "Autoencoder (known channel)", extra=True),
        # beyond the paper, opt-in: Aoudia & Hoydis' alternating receiver and transmitter
        # phases (the `quick`/`default` recipe until the channel-coding REVISION 2)
        *(ColumnSpec(f"{name} (ALTERNATING)", f"{kind}_ALT", f"{label}: alternating phases",
                     extra=True, opt_in=True, seed_name=name)
          for name, kind, label in (("REINFORCE", "REINFORCE", "REINFORCE"),
                                    ("A2C", "A2C", "Actor-Critic"))),
    )  # fmt: skip
    if not per_snr:
        return cols
    # beyond the paper, opt-in: a model per row, trained at that row's SNR only (the paper's
    # columns train one model over the whole grid); 6x the training of its paper column, and
    # A2C's also on CROSSING_EPISODES_FACTOR times the fidelity's episodes (30x)
    x = CROSSING_EPISODES_FACTOR
    return cols + tuple(
        ColumnSpec(f"{paper} (PER SNR)", f"{kind}_SNR", f"{label}: a model per SNR",
                   extra=True, opt_in=True, split_rows=True, seed_name=paper)
        for paper, kind, label in (("REINFORCE", "REINFORCE", "REINFORCE"),
                                   ("A2C", "A2C", "Actor-Critic"),
                                   ("AE (KNOWN CHANNEL)", "AE", "Autoencoder (known channel)"))
    ) + (
        ColumnSpec(f"A2C (PER SNR, {x}X EPISODES)", "A2C_SNR_LONG",
                   f"Actor-Critic: a model per SNR, {x}x the episodes", extra=True,
                   opt_in=True, split_rows=True, seed_name="A2C"),
    )  # fmt: skip


#: BLER and SNRs of the crossing figure (issue 22: the BLER 1e-2 operating point, where the best
#: found code crosses at about 4.70 dB and soft-ML Hamming at 4.73 dB).
CROSSING_BLER = 1e-2
_SNR_CROSSING = tuple(round(4.4 + 0.1 * i, 1) for i in range(7))
#: the training SNR of the crossing figure's point-trained columns, and how many times its
#: fidelity's channel-coding episodes the longer of them trains.
CROSSING_TRAIN_SNR_DB = 4.7
CROSSING_EPISODES_FACTOR = 5


#: the reference of ch_coding_bler: the best 16-point code of studies/best_code_search.py
#: (:func:`effcomm.codes.best_found_code`), ML-decoded over the known channel.
BEST_CODE_COLUMN = ColumnSpec(
    "BEST FOUND CODE (ML)", "BEST_CODE_ML", "Best 16-point code found (ML decoding)", extra=True
)


def _crossing_columns() -> tuple[ColumnSpec, ...]:
    """ch_coding_crossing.csv: the references, the paper's A2C and AE (KNOWN CHANNEL), and
    beyond the paper A2C trained at the crossing's SNR only, with the fidelity's budget and
    with :data:`CROSSING_EPISODES_FACTOR` times it (seeded as A2C: the same initialisation)."""
    snr, x = f"{CROSSING_TRAIN_SNR_DB:g}", CROSSING_EPISODES_FACTOR
    return (
        ColumnSpec("HAMMING (SOFT)", "HAMMING_SOFT", "HAMMING (soft ML decoding)", extra=True),
        BEST_CODE_COLUMN,
        ColumnSpec("A2C", "A2C", "Actor-Critic"),
        ColumnSpec("AE (KNOWN CHANNEL)", "AE", "Autoencoder (known channel)", extra=True),
        ColumnSpec(f"A2C ({snr} DB)", "A2C_AT", f"Actor-Critic trained at {snr} dB",
                   extra=True, seed_name="A2C"),
        ColumnSpec(f"A2C ({snr} DB, {x}X EPISODES)", "A2C_AT_LONG",
                   f"Actor-Critic trained at {snr} dB, {x}x the episodes", extra=True,
                   seed_name="A2C"),
    )  # fmt: skip


def _coding_columns(bn: bool = False) -> tuple[ColumnSpec, ...]:
    # Over bursty noise the bounds are those of the AWGN channel at the low-noise state's SNR:
    # that channel is less noisy at every use, so its bound holds for the BN channel too.
    at = " (AWGN at the low-state SNR)" if bn else ""
    return (
        ColumnSpec("HAMMING", "HAMMING", "HAMMING"),
        *_coding_learned(per_snr=True),
        ColumnSpec("HAMMING (SOFT)", "HAMMING_SOFT", "HAMMING (soft ML decoding)", extra=True),
        *(() if bn else (BEST_CODE_COLUMN,)),
        ColumnSpec("SP59", "SP59", f"SP59 sphere-packing bound, n = 7{at}", extra=True),
        ColumnSpec(
            "NORMAL APPROX", "NORMAL_APPROX", f"Normal approximation, n = 7{at}", extra=True
        ),
    )


def _grid_csv(
    file, channel, points, delta, real=True, lb=True, M=7, p_b=0.0, panel="", real_max=False,
    warm_up=False, alternating=False,
):  # fmt: skip
    x = "PE" if channel == "bsc" else "SNR"
    cols = tuple(_grid_columns(real=real, lb=lb, real_max=real_max, warm_up=warm_up,
                               alternating=alternating, soft=channel != "bsc"))  # fmt: skip
    return CsvSpec(file, x, "grid", channel, points, cols, delta, M, p_b, panel)


def _bn_csvs() -> tuple[CsvSpec, ...]:
    out = []
    for p_b, tag in ((0.1, "p01"), (0.2, "p02")):
        for delta, noisy in ((0.0, ""), (_NOISY, "_noisy")):
            panel = f"$\\delta={delta:g}, p_b={p_b:g}$"
            out.append(
                _grid_csv(
                    f"bn_grid_world{noisy}_{tag}.csv",
                    "bn",
                    _SNR_GRID,
                    delta,
                    lb=False,
                    p_b=p_b,
                    panel=panel,
                    alternating=True,
                )
            )
    return tuple(out)


#: P(high -> high) of the opt-in Gilbert-Elliott variant of ch_coding_bler_bn: bursts of
#: 1 / (1 - 0.75) = 4 channel uses on average (about half a message of M = 7), at the paper's
#: stationary P(high) = p_b.
GE_P_HH = 0.75
#: the burst models of ch_coding_bler_bn_time_scales: (file suffix, time scale, p_hh, panel).
_BN_TIME_SCALES = (
    ("", "use", None, "state per channel use, i.i.d. (the paper's chain)"),
    ("_per_message", "message", None, "one state per message"),
    ("_gilbert_elliott", "use", GE_P_HH, f"Gilbert-Elliott, $p_{{hh}}={GE_P_HH:g}$"),
)


def _coding_bn_csvs(
    scales: tuple[tuple[str, str, float | None, str], ...] = _BN_TIME_SCALES[:1],
    titled: bool = False,
) -> tuple[CsvSpec, ...]:
    """ch_coding_bn01/02.csv (the paper's chain), and with ``scales`` the CSVs of other burst
    time scales (``ch_coding_bn01_per_message.csv``, ...), p_b = 0.1 then 0.2 per scale."""
    out = []
    for suffix, scale, p_hh, what in scales:
        for p_b, tag in ((0.1, "01"), (0.2, "02")):
            panel = f"$p_b={p_b:g}$" + (f", {what}" if titled else "")
            out.append(CsvSpec(f"ch_coding_bn{tag}{suffix}.csv", "SNR", "coding", "bn",
                               _SNR_CODING, _coding_columns(bn=True), p_b=p_b, panel=panel,
                               time_scale=scale, p_hh=p_hh))  # fmt: skip
    return tuple(out)


def _conv_columns(names: tuple[str, ...]) -> tuple[ColumnSpec, ...]:
    labels = {"BPSK BSC": "BPSK BSC ($P_e=0.05$)", "REAL AWGN": "Real AWGN (10 dB)",
              "BPSK AWGN": "BPSK AWGN (10 dB)"}  # fmt: skip
    return tuple(ColumnSpec(n, n, labels[n]) for n in names)


REGISTRY: dict[str, FigureSpec] = {
    f.name: f
    for f in (
        FigureSpec(
            "bsc_grid_world",
            "Joint learning over a BSC against separate learning with a (7,4) Hamming code.",
            (
                CsvSpec(
                    "bsc_grid_world.csv",
                    "PE",
                    "grid",
                    "bsc",
                    _PE,
                    _bsc_columns(),
                    panel="$\\delta=0$ | $\\delta=0.05$",
                ),
            ),
        ),
        FigureSpec(
            "awgn_grid_world",
            "Joint learning over an AWGN channel against separate learning with Hamming(7,4).",
            (
                _grid_csv(
                    "awgn_grid_world.csv",
                    "awgn",
                    _SNR_GRID,
                    0.0,
                    panel="$\\delta=0$",
                    real_max=True,
                    warm_up=True,
                    alternating=True,
                ),
                _grid_csv(
                    "awgn_grid_world_noisy.csv",
                    "awgn",
                    _SNR_GRID,
                    _NOISY,
                    panel="$\\delta=0.05$",
                    real_max=True,
                    warm_up=True,
                    alternating=True,
                ),
            ),
        ),
        FigureSpec(
            "bn_grid_world",
            "Joint learning over a bursty-noise channel against separate learning with "
            "Hamming(7,4).",
            _bn_csvs(),
        ),
        FigureSpec(
            "bw_affec",
            "Effect of the channel bandwidth M on joint learning over AWGN.",
            (
                CsvSpec(
                    "awgn_grid_world.csv",
                    "SNR",
                    "grid",
                    "awgn",
                    _SNR_GRID,
                    tuple(_joint_columns(True, alternating=True)),
                    panel="$M=7$",
                ),
                CsvSpec(
                    "awgn_grid_world_m10.csv",
                    "SNR",
                    "grid",
                    "awgn",
                    _SNR_GRID,
                    tuple(
                        replace(c, label=c.label.replace("$M=7$", "$M=10$"))
                        for c in _joint_columns(True, alternating=True)
                    ),
                    M=10,
                    panel="$M=10$",
                ),
            ),
        ),
        FigureSpec(
            "mdp_convergence",
            "Steps per episode over training (M = 7, delta = 0).",
            (
                CsvSpec(
                    "conv_mdp.csv",
                    "Step",
                    "grid",
                    "mixed",
                    (),
                    _conv_columns(("BPSK BSC", "REAL AWGN", "BPSK AWGN")),
                ),
            ),
        ),
        FigureSpec(
            "bsc_vis",
            "Codewords sent and path taken, separate (HC) against joint, M = 7, p_e = 0.2.",
            draws_from="bsc_grid_world",
            drawer="effcomm.experiments.bsc_vis:reproduce_bsc_vis",
        ),
        FigureSpec(
            "ch_coding_bler",
            "BLER of learned codes and Hamming(7,4) over AWGN.",
            (
                CsvSpec(
                    "ch_coding_awgn.csv", "SNR", "coding", "awgn", _SNR_CODING, _coding_columns()
                ),
            ),
        ),
        FigureSpec(
            "ch_coding_bler_bn",
            "BLER of learned codes and Hamming(7,4) over bursty noise (sigma_b = 2).",
            _coding_bn_csvs(),
        ),
        FigureSpec(
            "ch_coding_bler_bn_time_scales",
            "Beyond the paper: ch_coding_bler_bn under three readings of the burst model's time "
            "scale (sigma_b = 2, stationary P(high) = p_b): state per channel use (the paper's "
            f"chain), per message, and a Gilbert-Elliott chain with p_hh = {GE_P_HH:g}.",
            _coding_bn_csvs(_BN_TIME_SCALES, titled=True),
            opt_in=True,
        ),
        FigureSpec(
            "ch_coding_crossing",
            "Beyond the paper: BLER over AWGN around 1e-2 on a fixed number of blocks per point "
            "(the fidelity's most), and the SNR at which each code crosses it "
            "(Data/ch_coding_crossings.csv): can a model-free code reach the best code found?",
            (
                CsvSpec(
                    "ch_coding_crossing.csv",
                    "SNR",
                    "coding",
                    "awgn",
                    _SNR_CROSSING,
                    _crossing_columns(),
                    panel="AWGN, BLER near $10^{-2}$",
                    crossing_bler=CROSSING_BLER,
                ),
            ),
            opt_in=True,
        ),
        FigureSpec(
            "ch_coding_convergence",
            "BLER at 5 dB over training episodes.",
            (
                CsvSpec(
                    "conv_ch_code.csv",
                    "Step",
                    "coding",
                    "awgn",
                    (),
                    _coding_learned(),
                ),
            ),
        ),
    )
}

"""Figure drawing: rows left empty and teams stuck at t_max."""

import math

import matplotlib.pyplot as plt

from effcomm.experiments.columns import make_tasks
from effcomm.experiments.plots import plot_figure
from effcomm.experiments.registry import REGISTRY
from effcomm.fidelity import FIDELITIES


def test_grid_plot_joins_computed_rows_and_marks_stuck_teams(tmp_path, monkeypatch):
    fig = REGISTRY["awgn_grid_world"]
    tables = {}
    for csv in fig.csvs:
        n = len(csv.points)
        table = {c.name: [3.0 + 0.1 * i for i in range(n)] for c in csv.columns}
        table["BINARY"] = [190.0 if i == 0 else 4.0 if i % 2 == 0 else math.nan for i in range(n)]
        tables[csv.file] = ("SNR", list(csv.points), table)
    drawn = []
    monkeypatch.setattr(plt, "close", lambda f: drawn.append(f))
    path = plot_figure(fig, tables, tmp_path / "f.png")
    assert path.read_bytes()[:4] == b"\x89PNG"
    ax = drawn[0].axes[0]
    binary = next(ln for ln in ax.get_lines() if "BPSK" in str(ln.get_label()))
    assert not any(math.isnan(y) for y in binary.get_ydata())
    assert len(binary.get_xdata()) == 5  # rows 0, 2, 4, 6, 8
    top = ax.get_ylim()[1]
    assert top < 190.0  # the stuck point is drawn on the top edge, not squashing the rest
    plt.close("all")


def test_quick_trains_joint_columns_at_the_ends_of_the_snr_sweeps():
    quick = FIDELITIES["quick"]
    csv = REGISTRY["awgn_grid_world"].csvs[0]
    binary = next(c for c in csv.columns if c.kind == "BINARY")
    opt = next(c for c in csv.columns if c.kind == "OPT")
    (task,) = make_tasks(csv, binary, 0, quick, "cpu")
    assert task.rows == (0, 8)
    assert len(make_tasks(csv, opt, 0, quick, "cpu")) == 9
    (full,) = make_tasks(csv, binary, 0, FIDELITIES["default"], "cpu")
    assert full.rows == tuple(range(9))
    bsc = REGISTRY["bsc_grid_world"].csvs[0]
    (task,) = make_tasks(bsc, next(c for c in bsc.columns if c.kind == "BINARY"), 0, quick, "cpu")
    assert task.rows == tuple(range(len(bsc.points)))  # the p_e sweep is trained everywhere


def test_a_one_panel_figure_wraps_its_title_to_its_width(tmp_path, monkeypatch):
    import dataclasses

    csv = REGISTRY["bn_grid_world"].csvs[0]
    fig = dataclasses.replace(REGISTRY["bn_grid_world"], csvs=(csv,))  # as `--csv` draws it
    table = {c.name: [3.0] * len(csv.points) for c in csv.columns}
    drawn = []
    monkeypatch.setattr(plt, "close", lambda f: drawn.append(f))
    plot_figure(fig, {csv.file: ("SNR", list(csv.points), table)}, tmp_path / "f.png")
    title = drawn[0]._suptitle
    assert len(fig.caption) > 80
    assert max(len(line) for line in title.get_text().splitlines()) <= 80
    renderer = drawn[0].canvas.get_renderer()
    box = title.get_window_extent(renderer)
    assert box.x0 >= 0 and box.x1 <= drawn[0].bbox.x1  # inside the figure
    plt.close("all")


def test_bw_affec_labels_each_panel_with_its_bandwidth():
    m7, m10 = REGISTRY["bw_affec"].csvs
    assert all("$M=7$" in c.label for c in m7.columns)
    assert all("$M=10$" in c.label and "$M=7$" not in c.label for c in m10.columns)


def test_a_panel_with_no_computed_column_is_left_out(tmp_path, monkeypatch):
    # bsc_grid_world.csv holds both delta panels; only delta = 0 columns were run.
    fig = REGISTRY["bsc_grid_world"]
    csv = fig.csvs[0]
    ran = [c for c in csv.columns if c.delta is None][:3]
    table = {c.name: [3.0] * len(csv.points) for c in ran}
    drawn = []
    monkeypatch.setattr(plt, "close", lambda f: drawn.append(f))
    plot_figure(fig, {csv.file: ("PE", list(csv.points), table)}, tmp_path / "f.png")
    visible = [ax for ax in drawn[0].axes if ax.get_visible()]
    assert len(visible) == 1 and visible[0].get_title() == "$\\delta=0$"
    # With a delta = 0.05 column as well, both panels are drawn.
    noisy = next(c for c in csv.columns if c.delta is not None)
    table[noisy.name] = [3.0] * len(csv.points)
    plot_figure(fig, {csv.file: ("PE", list(csv.points), table)}, tmp_path / "g.png")
    assert len([ax for ax in drawn[1].axes if ax.get_visible()]) == 2
    plt.close("all")

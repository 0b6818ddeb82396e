"""The bsc_vis figure: episode choice, drawing, and reuse of a bsc_grid_world run's agents."""

import torch

from effcomm.baselines import optimal_separation
from effcomm.baselines.grid_optimal import shortest_path_steps
from effcomm.channels import ChannelSpec
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.experiments.bsc_vis import (
    VIS_P_E,
    _env,
    _errors,
    pick_episode,
    plot_bsc_vis,
    reproduce_bsc_vis,
)
from effcomm.experiments.registry import REGISTRY
from effcomm.experiments.tasks import Task, run_dir
from effcomm.fidelity import FIDELITIES
from effcomm.train.guided_robot import (
    default_joint_config,
    save_joint,
    save_separation,
    train_joint,
)


def test_pick_episode_follows_the_rule_and_shares_the_start():
    sep = optimal_separation(8, 0.0, hc_mapping())
    other = optimal_separation(8, 0.0, rc_mapping(0))
    seed, a, b = pick_episode(sep, other)
    assert max(_errors(a)) >= 2
    assert len(a.steps) <= 10 and len(b.steps) <= 10
    assert a.treasure == b.treasure and a.steps[0].scout == b.steps[0].scout
    env = _env(seed)
    env.reset()
    start = int(shortest_path_steps(8)[int(env.scout_cell[0]), int(env.treasure_cell[0])])
    assert start >= 3
    # common random numbers: the first channel use flips the same bits in both episodes
    flips_a = torch.sign(a.steps[0].received) != torch.sign(a.steps[0].sent)
    flips_b = torch.sign(b.steps[0].received) != torch.sign(b.steps[0].sent)
    assert torch.equal(flips_a, flips_b)


def test_plot_writes_a_png(tmp_path):
    sep = optimal_separation(8, 0.0, hc_mapping())
    _, a, b = pick_episode(sep, sep)
    path = plot_bsc_vis(a, b, tmp_path / "f" / "bsc_vis.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_reproduce_reuses_the_grid_world_runs(tmp_path):
    """With the bsc_grid_world BINARY member (p_e = 0.2) and the noiseless DQN already in OUT,
    the figure loads them instead of training."""
    grid = REGISTRY["bsc_grid_world"]
    csv = next(c for c in grid.csvs if c.delta == 0.0)
    col = next(c for c in csv.columns if c.kind == "BINARY")
    row = list(csv.points).index(VIS_P_E)
    task = Task(csv, col, (row,), 0, FIDELITIES["quick"], "cpu", str(tmp_path))
    cfg = default_joint_config(
        "quick", channels=(ChannelSpec("bsc", p_e=VIS_P_E),), env_steps=2_048, num_envs=64,
        learning_starts=64,
    )  # fmt: skip
    save_joint(run_dir(task) / f"row{row}", train_joint(cfg)[0], {"mean_steps": 0.0})
    table = torch.as_tensor(optimal_separation(8, 0.0, hc_mapping()).policy)
    save_separation(tmp_path / "runs" / "noiseless_dqn" / "quick-s0-delta0", table, "HC",
                    ChannelSpec("noiseless"), 0.0, {})  # fmt: skip
    res = reproduce_bsc_vis(tmp_path, "quick", seed=0)
    assert any("loaded" in n for n in res.notes)
    assert res.png_path.is_file()
    text = res.text_path.read_text()
    assert "Separate learning" in text and "Joint learning" in text
    assert f"episode seed {res.seed}" in text

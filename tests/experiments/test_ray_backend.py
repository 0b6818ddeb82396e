"""The Ray backend: a small sweep on a local Ray instance gives the local backend's CSVs."""

from __future__ import annotations

import importlib.util

import pytest

from effcomm.experiments.reproduce import reproduce
from effcomm.experiments.store import RESULT_FILE

pytestmark = [
    pytest.mark.skipif(
        importlib.util.find_spec("ray") is None,
        reason='ray is not installed (pip install "effcomm[ray]")',
    ),
    pytest.mark.slow,  # a Ray instance and its workers: 10-75 s
]

FILES = ("ch_coding_awgn.csv",)


@pytest.fixture(scope="module")
def ray_2cpus():
    import ray

    ray.init(
        num_cpus=2,
        include_dashboard=False,
        logging_level="ERROR",
        runtime_env={"env_vars": {"OMP_NUM_THREADS": "1"}},
    )
    yield ray
    ray.shutdown()


def test_ray_sweep_equals_local_and_its_results_come_back(tmp_path, ray_2cpus):
    cols = ["HAMMING", "SP59"]
    local, remote = tmp_path / "local", tmp_path / "ray"
    reproduce("ch_coding_bler", local, columns=cols, progress=False)
    res = reproduce("ch_coding_bler", remote, columns=cols, progress=False, backend="ray")
    assert not res.failures, [str(f) for f in res.failures]
    assert res.computed == 12
    for f in FILES:
        assert (remote / "Data" / f).read_bytes() == (local / "Data" / f).read_bytes()
    # The tasks ran in temporary folders on the workers: their files travelled back, so a
    # rerun finds every point finished.
    assert len(list(remote.glob(f"runs/**/{RESULT_FILE}"))) == 12
    again = reproduce("ch_coding_bler", remote, columns=cols, progress=False, backend="ray")
    assert (again.cached, again.computed) == (12, 0)


def test_a_trained_column_is_the_same_on_ray_as_locally_with_more_threads(
    tmp_path, ray_2cpus, set_budget
):
    """A trained column's CSV is the same on Ray as in a local run whose process has 2 threads
    (issue 24: DDPG and A2C differed). At this budget 2 threads train to the same numbers as 1
    here, so what makes it hold at any budget, one thread per task, is tested on its own
    (tests/experiments/test_task_lock.py)."""
    import torch

    set_budget("quick", coding={"episodes": 40_000, "batch_size": 2_000, "eval_every": 20_000,
                                "eval_blocks": 2_000})  # fmt: skip
    cols = ["A2C"]
    local, remote = tmp_path / "local", tmp_path / "ray"
    threads = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        reproduce("ch_coding_bler", local, columns=cols, progress=False, seed=7)
        assert torch.get_num_threads() == 2  # restored after the task
    finally:
        torch.set_num_threads(threads)
    res = reproduce("ch_coding_bler", remote, columns=cols, progress=False, backend="ray",
                    seed=7)  # fmt: skip
    assert not res.failures, [str(f) for f in res.failures]
    for f in FILES:
        assert (remote / "Data" / f).read_bytes() == (local / "Data" / f).read_bytes()

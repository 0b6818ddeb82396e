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

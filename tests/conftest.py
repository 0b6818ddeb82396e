"""Shared test set-up."""

import importlib.util
import signal
import sys
from pathlib import Path

import pytest
import torch

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(autouse=True)
def _seed_torch_global_rng():
    """Seed torch's global generator before every test.

    Code that draws without an explicit ``generator`` (a network's default initialisation, a bare
    ``torch.randn``) then sees the same numbers whatever tests ran before, so a result cannot
    depend on the test order or on which tests were selected.
    """
    torch.manual_seed(0)


@pytest.fixture
def set_budget(monkeypatch):
    """``set_budget(fidelity, joint=..., noiseless=..., coding=...)`` gives ``fidelity`` other
    trainer budgets for one test: an :mod:`effcomm.fidelity` budget, or a dict of the fields
    to change."""
    from dataclasses import replace

    from effcomm.fidelity import FIDELITIES

    def set_(fidelity: str, **budgets: object) -> None:
        fid = FIDELITIES[fidelity]
        new = {
            k: replace(getattr(fid, k), **v) if isinstance(v, dict) else v
            for k, v in budgets.items()
        }
        monkeypatch.setitem(FIDELITIES, fidelity, replace(fid, **new))

    return set_


def _raise_terminated(signum, frame):
    from effcomm.errors import Terminated

    raise Terminated


@pytest.fixture
def python_signal_handlers():
    """Ctrl-C raises KeyboardInterrupt and SIGTERM :class:`~effcomm.errors.Terminated` (as under
    the CLI), whatever the test process inherited: a shell's background job, and so its pytest
    workers, ignores SIGINT."""
    previous = [signal.signal(signal.SIGINT, signal.default_int_handler),
                signal.signal(signal.SIGTERM, _raise_terminated)]  # fmt: skip
    yield
    signal.signal(signal.SIGINT, previous[0])
    signal.signal(signal.SIGTERM, previous[1])


@pytest.fixture
def load_study():
    """``load_study(name)``: the module ``studies/<name>.py``, executed with ``studies/`` on
    ``sys.path`` so that it can import the studies beside it (as when run from there)."""

    def load(name: str):
        sys.path.insert(0, str(STUDIES))
        try:
            spec = importlib.util.spec_from_file_location(name, STUDIES / f"{name}.py")
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        finally:
            sys.path.remove(str(STUDIES))
        return module

    return load

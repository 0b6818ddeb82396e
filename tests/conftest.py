"""Shared test set-up."""

import pytest
import torch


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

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

"""The paper's networks (Table "DNN architecture and hyperparameters"): MLPs of 64-64 with ReLU,
weights initialised N(0, 0.01^2)."""

from __future__ import annotations

from collections.abc import Sequence

from torch import nn

__all__ = ["PAPER_HIDDEN", "PAPER_INIT_STD", "check_learning_config", "mlp"]

PAPER_HIDDEN: tuple[int, ...] = (64, 64)
PAPER_INIT_STD = 0.01


def mlp(
    in_dim: int,
    out_dim: int,
    hidden: Sequence[int] = PAPER_HIDDEN,
    init_std: float | None = PAPER_INIT_STD,
) -> nn.Sequential:
    """``Linear -> ReLU -> ... -> Linear``: ``[batch, in_dim] -> [batch, out_dim]``.

    Args:
        in_dim: input features.
        out_dim: outputs (|A| for a DQN, 1 for a critic, dim(A) for a policy).
        hidden: hidden layer widths (the paper: 64, 64).
        init_std: weights ~ N(0, init_std^2) and zero biases (the paper: 0.01); None keeps
            PyTorch's default initialisation.
    """
    if in_dim < 1 or out_dim < 1 or any(h < 1 for h in hidden):
        raise ValueError(f"layer sizes must be >= 1, got {in_dim}, {list(hidden)}, {out_dim}")
    dims = [in_dim, *hidden, out_dim]
    layers: list[nn.Module] = []
    for i in range(len(dims) - 1):
        layers.append(nn.Linear(dims[i], dims[i + 1]))
        if i < len(dims) - 2:
            layers.append(nn.ReLU())
    net = nn.Sequential(*layers)
    if init_std is not None:
        for m in net:
            if isinstance(m, nn.Linear):
                nn.init.normal_(m.weight, 0.0, init_std)
                nn.init.zeros_(m.bias)
    return net


def check_learning_config(cfg: object) -> None:
    """The checks every learner config shares: ``gamma`` and ``tau`` in [0, 1], ``batch_size``
    and ``replay_capacity`` >= 1 (ValueError naming the field and its range)."""
    for name in ("gamma", "tau"):
        v = getattr(cfg, name)
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"{name} must be in [0, 1], got {v!r}")
    for name in ("batch_size", "replay_capacity"):
        v = getattr(cfg, name)
        if int(v) < 1:
            raise ValueError(f"{name} must be >= 1, got {v!r}")

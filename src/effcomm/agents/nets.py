"""The paper's networks (Table "DNN architecture and hyperparameters"): MLPs of 64-64 with ReLU,
weights initialised N(0, 0.01^2).

:func:`mlp` is one network ``[batch, in_dim] -> [batch, out_dim]`` (the channel-coding agents);
:class:`EnsembleMLP` is ``K`` of them with stacked weights, ``[K, batch, in_dim] -> [K, batch,
out_dim]`` (the guided-robot and comm agents, :mod:`effcomm.agents.dqn` and
:mod:`effcomm.agents.ddpg`); :func:`soft_update` moves target networks of either towards their
online networks.
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Sequence

import torch
from torch import Tensor, nn

__all__ = [
    "PAPER_HIDDEN",
    "PAPER_INIT_STD",
    "EnsembleMLP",
    "mlp",
    "orthogonal_init_",
    "soft_update",
]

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


class EnsembleMLP(nn.Module):
    """``K`` MLPs ``Linear -> ReLU -> ... -> Linear`` with stacked weights.

    The same architecture and initialisation as :func:`mlp`, batched:
    ``x: [K, B, in_dim] -> [K, B, out_dim]``.

    Args:
        num_models: ``K``.
        in_dim: input features.
        out_dim: output features.
        hidden: hidden widths (the paper: 64, 64).
        init_std: weights ~ N(0, init_std^2), zero biases (the paper: 0.01); ``None`` is
            PyTorch's ``nn.Linear`` default (uniform in +-1/sqrt(fan_in), weights and biases).
        generator: source of the initial weights (the global RNG is never used).
    """

    def __init__(
        self,
        num_models: int,
        in_dim: int,
        out_dim: int,
        hidden: Sequence[int] = PAPER_HIDDEN,
        init_std: float | None = PAPER_INIT_STD,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__()
        if num_models < 1 or in_dim < 1 or out_dim < 1 or any(h < 1 for h in hidden):
            raise ValueError(
                f"num_models and layer sizes must be >= 1, got {num_models}, "
                f"{in_dim}, {list(hidden)}, {out_dim}"
            )
        if init_std is not None and not init_std > 0:
            raise ValueError(f"init_std must be > 0 or None, got {init_std!r}")
        self.num_models, self.in_dim, self.out_dim = num_models, in_dim, out_dim
        self.hidden = tuple(int(h) for h in hidden)
        self.init_std = init_std
        dims = [in_dim, *self.hidden, out_dim]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in itertools.pairwise(dims):
            w = torch.empty(num_models, fan_in, fan_out)
            b = torch.empty(num_models, 1, fan_out)
            if init_std is None:
                bound = 1.0 / math.sqrt(fan_in)
                w.uniform_(-bound, bound, generator=generator)
                b.uniform_(-bound, bound, generator=generator)
            else:
                w.normal_(0.0, init_std, generator=generator)
                b.zero_()
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(b))

    def forward(self, x: Tensor) -> Tensor:
        """``x: [K, B, in_dim] -> [K, B, out_dim]``."""
        # the lists' own dicts: iterating a ParameterList indexes it one string key at a
        # time, a third of this call's cost with one env per member (`paper`)
        layers = zip(self.weights._parameters.values(), self.biases._parameters.values(),
                     strict=True)  # fmt: skip
        n = len(self.weights)
        for i, (w, b) in enumerate(layers):
            x = torch.baddbmm(b, x, w)
            if i < n - 1:
                x = torch.relu(x)
        return x

    def tail(self, z: Tensor, start: int, inplace: bool = False) -> Tensor:
        """The layers from ``start`` on: ``z: [K, ..., hidden[start - 1]]``, the output of layer
        ``start - 1`` before its ReLU -> ``[K, ..., out_dim]`` (``start`` >= 1).

        ``inplace``: ``z`` may be overwritten. The ReLUs then reuse their inputs' memory, with
        the same values: with many rows (valuing candidate words), a fresh ``[K, rows, hidden]``
        buffer per ReLU costs time (bench/README.md, "In-place ReLUs").
        """
        shape = z.shape
        z = z.reshape(shape[0], -1, shape[-1])
        for i in range(start, len(self.weights)):
            # every z after the first is this loop's own
            act = torch.relu_(z) if inplace or i > start else torch.relu(z)
            z = torch.baddbmm(self.biases[i], act, self.weights[i])
        return z.view(*shape[:-1], z.shape[-1])

    def forward_at(self, x: Tensor, index: Tensor) -> Tensor:
        """The outputs at ``index`` only: ``x: [K, B, in_dim]``, ``index: [K, B]`` (long) ->
        ``[K, B]``, equal to ``forward(x).gather(-1, index[..., None])[..., 0]`` up to rounding.

        The last layer is evaluated for the indexed output of each sample alone: with many
        outputs (``2^M`` channel words) it is most of the cost of a Q update otherwise.
        """
        n = len(self.weights)
        for i in range(n - 1):
            x = torch.relu(torch.baddbmm(self.biases[i], x, self.weights[i]))
        w, b = self.weights[-1], self.biases[-1]  # [K, H, A], [K, 1, A]
        rows = w.transpose(1, 2).gather(1, index.unsqueeze(-1).expand(-1, -1, w.shape[1]))
        return (x * rows).sum(-1) + b[:, 0, :].gather(1, index)

    def member(self, k: int) -> EnsembleMLP:
        """A copy of model ``k`` alone, as an ensemble of one."""
        out = copy.deepcopy(self)
        out.num_models = 1
        with torch.no_grad():
            for p_out, p_in in zip(out.parameters(), self.parameters(), strict=True):
                p_out.data = p_in.data[k : k + 1].clone()
        return out


@torch.no_grad()
def orthogonal_init_(net: EnsembleMLP, generator: torch.Generator, out_gain: float = 1.0) -> None:
    """Re-draw ``net``'s weights in place: each member's layers orthogonal (gain sqrt(2) on the
    ReLU layers, ``out_gain`` on the output layer), every bias zero.

    A DQN scout on the channel output starts from it (``JointConfig.scout_init``): with
    PyTorch's default init the output biases dominate and the greedy decoder of a fresh network
    maps the 2^M words to a few of the 16 moves (studies/README.md, "Both agents learning").
    """
    n = len(net.weights)
    for i, w in enumerate(net.weights):
        gain = out_gain if i == n - 1 else math.sqrt(2.0)
        for k in range(w.shape[0]):
            t = torch.empty(w.shape[2], w.shape[1])  # [out, in], as nn.init expects
            torch.nn.init.orthogonal_(t, gain=gain, generator=generator)
            w[k].copy_(t.T)
    for b in net.biases:
        b.zero_()


@torch.no_grad()
def soft_update(
    target: nn.Module, online: nn.Module, tau: float, active: Tensor | None = None
) -> None:
    """Paper eq. target_update: ``theta^- <- tau theta + (1 - tau) theta^-``.

    ``active``: optional ``[K]`` bool over the leading model dimension of ensemble networks;
    where it is False the target's slice is left exactly as it is.
    """
    targets, onlines = list(target.parameters()), list(online.parameters())
    if active is None or bool(active.all()):
        torch._foreach_lerp_(targets, onlines, tau)
        return
    for t, o in zip(targets, onlines, strict=True):
        keep = active.to(t.device).view(-1, *([1] * (t.dim() - 1)))  # [K, 1, ...]
        t.copy_(torch.where(keep, torch.lerp(t, o, tau), t))

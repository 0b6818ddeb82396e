"""The transmitter and receiver networks of the channel-coding game (paper, Algorithm
"channel_coding"; Table "DNN architecture and hyperparameters": 64-64 ReLU MLPs).

The transmitter maps a message to ``M`` power-normalised channel inputs (paper eq. power_norm);
the receiver maps ``M`` channel outputs to ``2^B`` logits. Both are built by
:func:`effcomm.agents.nets.mlp`.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn
from torch.nn import functional as F  # noqa: N812

from effcomm.agents.nets import PAPER_HIDDEN, PAPER_INIT_STD, mlp
from effcomm.channels import power_normalize

__all__ = ["Receiver", "Transmitter"]


class Transmitter(nn.Module):
    """``mu(o)``: message ``m`` (one-hot ``[B, K]`` or integers ``[B]``) -> ``x: [B, M]``.

    ``forward`` returns the power-normalised signal (``||x||^2 = M``); :meth:`raw` the network
    output before normalisation.

    Args:
        num_messages: ``K = 2^B``.
        M: channel uses.
        hidden: hidden widths (paper: 64, 64).
        init_std: N(0, init_std^2) weight init (paper: 0.01); None = PyTorch default.
    """

    def __init__(
        self,
        num_messages: int = 16,
        M: int = 7,
        hidden: Sequence[int] = PAPER_HIDDEN,
        init_std: float | None = PAPER_INIT_STD,
    ) -> None:
        super().__init__()
        self.num_messages = num_messages
        self.M = M
        self.net = mlp(num_messages, M, hidden, init_std)

    def _one_hot(self, m: Tensor) -> Tensor:
        if m.dim() == 1 and not m.dtype.is_floating_point:
            return F.one_hot(m, self.num_messages).to(torch.get_default_dtype())
        return m

    def raw(self, m: Tensor) -> Tensor:
        """Network output before normalisation: ``[B]`` or ``[B, K]`` -> ``[B, M]``."""
        return self.net(self._one_hot(m))

    def forward(self, m: Tensor) -> Tensor:
        """Power-normalised channel inputs ``[B, M]``, ``||x_b||^2 = M``."""
        return power_normalize(self.raw(m))

    @torch.no_grad()
    def codebook(self) -> Tensor:
        """``[K, M]``: the normalised signal of every message."""
        eye = torch.eye(self.num_messages, device=next(self.parameters()).device)
        return self.forward(eye)


class Receiver(nn.Module):
    """``y: [B, M]`` channel outputs -> ``[B, K]`` logits over the messages.

    Trained with the cross-entropy of the true message; its log-probability of the true message
    is the transmitter's reward (see :meth:`reward`).
    """

    def __init__(
        self,
        num_messages: int = 16,
        M: int = 7,
        hidden: Sequence[int] = PAPER_HIDDEN,
        init_std: float | None = PAPER_INIT_STD,
    ) -> None:
        super().__init__()
        self.num_messages = num_messages
        self.M = M
        self.net = mlp(M, num_messages, hidden, init_std)

    def forward(self, y: Tensor) -> Tensor:
        """Logits ``[B, K]``."""
        return self.net(y)

    def log_probs(self, y: Tensor) -> Tensor:
        """``log Pr(c_k | y)``: ``[B, M]`` -> ``[B, K]``."""
        return F.log_softmax(self.net(y), dim=-1)

    def loss(self, y: Tensor, m: Tensor) -> Tensor:
        """Mean cross-entropy ``L_CE`` of the true messages ``m: [B]`` (paper eq. ce_reward)."""
        return F.cross_entropy(self.net(y), m)

    @torch.no_grad()
    def reward(self, y: Tensor, m: Tensor) -> Tensor:
        """``r = log Pr(m | y)``, ``[B]``: our reading of eq. ce_reward.

        The equation sums ``log Pr(c_k | y)`` over all ``k``; read with the one-hot target of the
        true message as weights (``-L_CE`` of one sample), only the true message's term remains.
        """
        return self.log_probs(y).gather(1, m[:, None]).squeeze(1)

    def decide(self, y: Tensor) -> Tensor:
        """Arg-max decisions ``[B]`` long."""
        return self.net(y).argmax(-1)

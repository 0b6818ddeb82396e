"""AE (KNOWN CHANNEL): supervised end-to-end training through the differentiable channel model.

Not model-free: the transmitter's gradient flows through ``y = channel(x)`` (the additive noise
of AWGN and of bursty noise is differentiable in ``x``). It is the reference the model-free
methods approach (Dorner et al. 2017; O'Shea and Hoydis 2017).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from effcomm.agents.coding.base import CodingConfig, CodingLearner

__all__ = ["AEConfig", "AELearner"]


@dataclass
class AEConfig(CodingConfig):
    """Hyperparameters of the known-channel autoencoder (only the shared ones)."""


class AELearner(CodingLearner):
    """One step: ``x = mu(m)``, ``y = channel(x)``, minimise CE(receiver(y), m) over both nets."""

    def __init__(self, config: AEConfig, num_messages, M, device, generator) -> None:
        super().__init__(config, num_messages, M, device, generator)
        params = list(self.transmitter.parameters()) + list(self.receiver.parameters())
        self.opt = torch.optim.Adam(params, lr=config.lr)

    def step(self, env, episodes_done: int) -> int:
        obs, m = env.observe_transmitter(), env.message
        y = env.transmit(self.transmitter(obs))  # [N, M], differentiable in x
        logits = self.receiver(y)
        loss = torch.nn.functional.cross_entropy(logits, m)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        env.step(torch.log_softmax(logits.detach(), -1))
        return env.num_envs

"""Replay buffer: preallocated tensors, one ring per ensemble member, uniform index sampling.

The one replay of every off-policy learner: the ``K`` models of a guided-robot ensemble
(:mod:`effcomm.train.guided_robot`), the comm learners' heads (:mod:`effcomm.comm.learner`,
``K = 1``) and the channel-coding learners' receiver and critic replays (the paper's ``R_1``,
``R_2``; :mod:`effcomm.agents.coding`, ``K = 1``).
"""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["ReplayBuffer"]


class ReplayBuffer:
    """A ring buffer of transitions for ``K`` models trained side by side.

    Every field is one preallocated tensor ``[K, capacity, *shape]``; :meth:`add` writes the
    same number of transitions ``n`` to every model's ring, :meth:`sample` draws ``batch_size``
    indices uniformly per model (with replacement) and gathers them.

    Args:
        capacity: transitions kept per model (the paper: 100K).
        fields: name -> ``(shape, dtype)`` of one transition's entry, e.g.
            ``{"obs": ((7,), torch.float32), "action": ((), torch.long)}``.
        num_models: ``K``.
        device: where the storage lives.

    Example:
        >>> buf = ReplayBuffer(4, {"x": ((), torch.long)})
        >>> buf.add(x=torch.tensor([[1, 2, 3]]))
        >>> len(buf), buf.sample(2, torch.Generator().manual_seed(0))["x"].shape
        (3, torch.Size([1, 2]))
    """

    def __init__(
        self,
        capacity: int,
        fields: dict[str, tuple[tuple[int, ...], torch.dtype]],
        num_models: int = 1,
        device: str | torch.device = "cpu",
    ) -> None:
        if int(capacity) < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity!r}")
        if int(num_models) < 1:
            raise ValueError(f"num_models must be >= 1, got {num_models!r}")
        if not fields:
            raise ValueError("fields must name at least one field")
        self.capacity = int(capacity)
        self.num_models = int(num_models)
        self.device = torch.device(device)
        self.storage: dict[str, Tensor] = {
            name: torch.zeros(
                (self.num_models, self.capacity, *shape), dtype=dtype, device=self.device
            )
            for name, (shape, dtype) in fields.items()
        }
        self._pos = 0
        self._size = 0
        self._rows = torch.arange(self.num_models, device=self.device).unsqueeze(1)  # [K, 1]

    def __len__(self) -> int:
        """Transitions stored per model."""
        return self._size

    def add(self, **batch: Tensor) -> None:
        """Append ``n`` transitions per model: each field ``[K, n, *shape]`` (all fields given)."""
        if batch.keys() != self.storage.keys():
            raise ValueError(f"add() needs exactly the fields {sorted(self.storage)}")
        n = next(iter(batch.values())).shape[1]
        if n == 0:
            return
        if n > self.capacity:  # only the newest capacity transitions survive
            batch = {k: v[:, -self.capacity :] for k, v in batch.items()}
            n = self.capacity
        if self._pos + n <= self.capacity:
            # no wrap: a copy into a slice, the same values as the indexed write below with a
            # third of its overhead per call (at `paper`, n = 1 and this runs twice per env step)
            for name, value in batch.items():
                self.storage[name].narrow(1, self._pos, n).copy_(value.detach())
        else:
            idx = (self._pos + torch.arange(n, device=self.device)) % self.capacity
            for name, value in batch.items():
                self.storage[name][:, idx] = value.detach().to(self.storage[name].dtype)
        self._pos = (self._pos + n) % self.capacity
        self._size = min(self._size + n, self.capacity)

    def sample(
        self, batch_size: int, generator: torch.Generator | None = None
    ) -> dict[str, Tensor]:
        """``batch_size`` transitions per model, uniform with replacement: ``[K, B, *shape]``."""
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = torch.randint(
            0, self._size, (self.num_models, batch_size), generator=generator, device=self.device
        )
        return {name: buf[self._rows, idx] for name, buf in self.storage.items()}

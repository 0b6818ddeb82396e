"""A replay buffer of preallocated tensors (the paper's ``R_1``, ``R_2``; |R| = 100K)."""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["ReplayBuffer"]


class ReplayBuffer:
    """Ring buffer of named tensor fields; :meth:`add` a batch, :meth:`sample` by index.

    Args:
        capacity: number of stored transitions, >= 1.
        shapes: field name -> per-item shape (``()`` for scalars) and dtype.
        device: where the storage lives.

    Example:
        >>> buf = ReplayBuffer(4, {"m": ((), torch.long)})
        >>> buf.add(m=torch.arange(6))
        >>> sorted(buf.fields["m"].tolist()), len(buf)
        ([2, 3, 4, 5], 4)
    """

    def __init__(
        self,
        capacity: int,
        shapes: dict[str, tuple[tuple[int, ...], torch.dtype]],
        device: torch.device | str = "cpu",
    ) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.fields = {
            k: torch.zeros((capacity, *s), dtype=dt, device=device) for k, (s, dt) in shapes.items()
        }
        self._pos = 0
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def add(self, **batch: Tensor) -> None:
        """Append a batch ``{name: [b, ...]}`` (oldest entries overwritten)."""
        b = next(iter(batch.values())).shape[0]
        if b >= self.capacity:  # only the newest `capacity` items survive
            batch = {k: v[-self.capacity :] for k, v in batch.items()}
            b = self.capacity
        idx = (self._pos + torch.arange(b)) % self.capacity
        for k, v in batch.items():
            self.fields[k][idx.to(self.fields[k].device)] = v.detach()
        self._pos = (self._pos + b) % self.capacity
        self._size = min(self._size + b, self.capacity)

    def sample(self, n: int, generator: torch.Generator) -> dict[str, Tensor]:
        """``n`` transitions uniformly with replacement: ``{name: [n, ...]}``."""
        if self._size == 0:
            raise RuntimeError("sample() from an empty ReplayBuffer")
        dev = next(iter(self.fields.values())).device
        idx = torch.randint(self._size, (n,), generator=generator, device=dev)
        return {k: v[idx] for k, v in self.fields.items()}

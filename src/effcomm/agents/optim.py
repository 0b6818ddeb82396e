"""Adam for an ensemble of ``K`` models whose step can leave some members exactly as they are.

Every parameter of an :class:`~effcomm.agents.nets.EnsembleMLP` has the model on its leading
dimension, ``[K, ...]``, and Adam is elementwise, so member ``k``'s slice of the weights and of
the moment estimates is its own. What the members share is PyTorch's step counter (one scalar per
parameter tensor, behind the bias corrections). A zero gradient does not freeze a member either:
its momentum still moves its weights. :class:`EnsembleAdam` therefore takes an ``active: [K]``
mask. A member where it is False keeps its weights, its moment estimates and its own step count
bit for bit; the others take the Adam step that they would take alone (up to rounding).

While every step has had every member active, :meth:`EnsembleAdam.step` is PyTorch's own Adam
step, bit for bit. The first step with a partial mask gives each parameter a per-member count,
``state["member_step"]: [K]``; from then on every step takes the masked path, with per-member
bias corrections (``state["step"]`` keeps counting calls).
"""

from __future__ import annotations

from collections.abc import Iterable

import torch
from torch import Tensor, nn

__all__ = ["EnsembleAdam"]


class EnsembleAdam(torch.optim.Adam):
    """:class:`torch.optim.Adam` (no weight decay, no AMSGrad) over ensemble parameters
    ``[K, ...]``, with per-member steps.

    Args:
        params: parameters, each with ``num_models`` on its leading dimension.
        num_models: ``K``.
        lr: learning rate.
        foreach: as :class:`torch.optim.Adam`.
    """

    def __init__(
        self,
        params: Iterable[nn.Parameter],
        num_models: int,
        lr: float = 1e-3,
        foreach: bool | None = True,
    ) -> None:
        super().__init__(params, lr=lr, foreach=foreach)
        self.num_models = num_models
        for group in self.param_groups:
            for p in group["params"]:
                if p.dim() < 1 or p.shape[0] != num_models:
                    raise ValueError(
                        f"every parameter needs num_models = {num_models} leading, got "
                        f"{tuple(p.shape)}"
                    )

    def member_steps(self) -> Tensor:
        """``[K]`` float: the Adam steps each member has taken (0 before the first)."""
        for group in self.param_groups:
            for p in group["params"]:
                st = self.state.get(p)
                if st:
                    if "member_step" in st:
                        return st["member_step"].detach().clone().double()
                    return torch.full((self.num_models,), float(st["step"]), dtype=torch.float64)
        return torch.zeros(self.num_models, dtype=torch.float64)

    def _per_member(self) -> bool:
        """Whether the members' step counts have been split (a partial mask was taken)."""
        return any(
            "member_step" in self.state.get(p, {})
            for group in self.param_groups
            for p in group["params"]
        )

    @torch.no_grad()
    def step(self, closure=None, active: Tensor | None = None):  # type: ignore[override]
        """One Adam step of the members where ``active: [K]`` (bool) is True (None: all).

        An inactive member's parameters and state are left exactly unchanged, whatever its
        gradient. ``closure`` is as :meth:`torch.optim.Optimizer.step`.
        """
        if active is not None:
            active = active.to(torch.bool).reshape(-1)
            if active.shape[0] != self.num_models:
                raise ValueError(f"active needs {self.num_models} entries, got {active.shape[0]}")
            if bool(active.all()):
                active = None
        if active is None and not self._per_member():
            return super().step(closure)
        loss = None
        if closure is not None:
            with torch.enable_grad():
                loss = closure()
        if active is None:
            active = torch.ones(self.num_models, dtype=torch.bool)
        for group in self.param_groups:
            self._masked_group_step(group, active)
        return loss

    def _masked_group_step(self, group: dict, active: Tensor) -> None:
        beta1, beta2 = group["betas"]
        lr, eps = group["lr"], group["eps"]
        if group["weight_decay"] or group["amsgrad"] or group["maximize"]:
            raise ValueError("EnsembleAdam's masked step has no weight decay, AMSGrad, maximize")
        K = self.num_models
        for p in group["params"]:
            if p.grad is None:
                continue
            st = self.state[p]
            if len(st) == 0:  # as torch.optim.Adam's lazy initialisation
                st["step"] = torch.tensor(0.0, dtype=torch.float32)
                st["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                st["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
            if "member_step" not in st:  # in the parameter's dtype, as load_state_dict casts it
                st["member_step"] = torch.full((K,), float(st["step"]), dtype=p.dtype)
            st["step"] += 1
            mask = active.to(p.device)
            member_step = st["member_step"]
            member_step += mask.to(member_step.dtype)
            keep = mask.view(K, *([1] * (p.dim() - 1)))  # [K, 1, ...]
            g, exp_avg, exp_avg_sq = p.grad, st["exp_avg"], st["exp_avg_sq"]
            new_avg = torch.lerp(exp_avg, g, 1 - beta1)
            new_sq = (exp_avg_sq * beta2).addcmul_(g, g, value=1 - beta2)
            t = member_step.double().clamp_min(1.0)  # never-active members: masked below
            bc1 = (1 - beta1**t).to(p.dtype).view_as(keep)
            bc2_sqrt = (1 - beta2**t).sqrt().to(p.dtype).view_as(keep)
            denom = (new_sq.sqrt() / bc2_sqrt).add_(eps)
            new_p = p - (lr / bc1) * new_avg / denom
            exp_avg.copy_(torch.where(keep, new_avg, exp_avg))
            exp_avg_sq.copy_(torch.where(keep, new_sq, exp_avg_sq))
            p.copy_(torch.where(keep, new_p, p))

"""Who talks to whom: the links of a communication topology.

A topology is a list of ``(sender, receiver)`` agent pairs, one point-to-point link each, or
``"broadcast"``: every agent hears every other agent, each ordered pair its own link (with its own
independent channel noise). Links are kept in a canonical order, by receiver then sender in the
order of ``possible_agents``; a receiver's ``received`` rows follow that order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import Tensor

__all__ = ["Topology", "resolve_topology"]

TopologySpec = str | Sequence[tuple[str, str]]


@dataclass(frozen=True)
class Topology:
    """The links between ``agents``, with the index maps the wrapper needs.

    Attributes:
        agents: all possible agents, in the env's order.
        links: ``(sender, receiver)`` pairs in canonical order (receiver, then sender).
    """

    agents: tuple[str, ...]
    links: tuple[tuple[str, str], ...]

    @property
    def senders(self) -> tuple[str, ...]:
        """Agents with at least one outgoing link, in env order."""
        out = {s for s, _ in self.links}
        return tuple(a for a in self.agents if a in out)

    @property
    def receivers(self) -> tuple[str, ...]:
        """Agents with at least one incoming link, in env order."""
        inc = {r for _, r in self.links}
        return tuple(a for a in self.agents if a in inc)

    def incoming(self, receiver: str) -> tuple[str, ...]:
        """The senders ``receiver`` hears, in the order of its ``received`` rows."""
        return tuple(s for s, r in self.links if r == receiver)

    def link_senders(self) -> Tensor:
        """``[n_links]`` long: the agent index of each link's sender."""
        idx = {a: i for i, a in enumerate(self.agents)}
        return torch.tensor([idx[s] for s, _ in self.links], dtype=torch.long)

    def adjacency(self) -> Tensor:
        """``[n_agents, n_agents]`` float, ``A[r, s] = 1`` where ``s`` sends to ``r``."""
        idx = {a: i for i, a in enumerate(self.agents)}
        a = torch.zeros(len(self.agents), len(self.agents))
        for s, r in self.links:
            a[idx[r], idx[s]] = 1.0
        return a


def resolve_topology(spec: TopologySpec, agents: Sequence[str]) -> Topology:
    """Turn ``"broadcast"`` or a list of ``(sender, receiver)`` pairs into a :class:`Topology`.

    Raises:
        ValueError: naming ``topology`` when the spec is malformed, names an unknown agent, has
            a self-link or a duplicate link, or has no link at all.
    """
    agents = tuple(agents)
    if len(set(agents)) != len(agents):
        raise ValueError(f"agent names must be unique, got {list(agents)}")
    if isinstance(spec, str):
        if spec != "broadcast":
            raise ValueError(
                f"topology must be 'broadcast' or a list of (sender, receiver) pairs, got {spec!r}"
            )
        pairs = [(s, r) for s in agents for r in agents if s != r]
    else:
        try:
            pairs = [(s, r) for s, r in spec]
        except (TypeError, ValueError):
            raise ValueError(
                f"topology must be 'broadcast' or a list of (sender, receiver) pairs, got {spec!r}"
            ) from None
        seen: set[tuple[str, str]] = set()
        for s, r in pairs:
            for name in (s, r):
                if name not in agents:
                    raise ValueError(f"topology names unknown agent {name!r}; agents: {agents}")
            if s == r:
                raise ValueError(f"topology has a self-link ({s!r}, {r!r})")
            if (s, r) in seen:
                raise ValueError(f"topology has the link ({s!r}, {r!r}) twice")
            seen.add((s, r))
    if not pairs:
        raise ValueError("topology must have at least one link (two agents or more)")
    order = {a: i for i, a in enumerate(agents)}
    links = tuple(sorted(pairs, key=lambda sr: (order[sr[1]], order[sr[0]])))
    return Topology(agents, links)

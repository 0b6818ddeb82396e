"""The guided-robot grid world, vectorised: N parallel episodes stepped by a few torch ops.

Paper, Section "Guided Robot with Point-to-Point Communications". A *guide* sees the scout's and
the treasure's positions on an ``L x L`` grid and sends a message of ``M`` channel uses; the
*scout* sees only the channel output and takes one of 16 moves. Reward +10 when the scout is on
the treasure after its move (the episode terminates), -1 otherwise.

Batching contract of :class:`GuidedRobotVecEnv`:

- every tensor has a leading ``num_envs`` dimension ``N``; rewards and done flags are ``[N]``;
- one time step is ``y = env.transmit(message)`` (the guide's message through the channel, the
  scout's observation) followed by ``env.step(move)``;
- done episodes reset inside :meth:`~GuidedRobotVecEnv.step` (gymnasium's "same-step" autoreset):
  the returned observation of a done env is the first one of its next episode, the terminal one is
  in ``info["final_observation"]``.

Cell convention: a position ``(x, y)`` with ``x, y in {0, ..., L-1}`` is the cell index
``cell = x * L + y`` (:func:`cell_index`, :func:`cell_position`); the one-hot observations use the
same index. Tables of the baselines are indexed ``[treasure_cell, scout_cell]``.
"""

from __future__ import annotations

import math
from typing import Literal

import torch
from torch import Tensor

from effcomm.channels.base import Channel, power_normalize
from effcomm.channels.noiseless import Noiseless
from effcomm.checks import check_int, check_probability
from effcomm.envs.moves import MOVE_LIST, NEIGHBOUR_LIST

__all__ = [
    "MOVES",
    "NEIGHBOURS",
    "GuidedRobotVecEnv",
    "cell_index",
    "cell_position",
    "message_index_to_symbols",
]

#: The scout's 16 moves ``[dx, dy]`` in the paper's order (the action set A of the paper).
MOVES = torch.tensor(MOVE_LIST, dtype=torch.long)
#: The 8 transition-noise displacements ``z`` in the paper's order.
NEIGHBOURS = torch.tensor(NEIGHBOUR_LIST, dtype=torch.long)

# Tables indexed by the state (L^4 pairs) make a step a few gathers. Above these sizes slower
# arithmetic replaces them: the observation table for L > 12, the next-state table for L > 22
# (L > 13 when delta > 0).
_OBS_TABLE_MAX_BYTES = 32 * 2**20
_NEXT_TABLE_MAX_ENTRIES = 2**22
# The tables that always exist grow with the L^4 states too: the pair ids (int64) and the hit
# flags (bool) are kept, and building them takes a few more int64 [L^4] arrays; measured peak
# about 43 bytes per state (L = 56, delta > 0). L is bounded so that 48 bytes per state fit in
# 1 GiB: L <= 68. Larger grids would need a table-free environment.
_STATE_BYTES = 48
_STATE_TABLES_MAX_BYTES = 2**30
_L_MAX = math.isqrt(math.isqrt(_STATE_TABLES_MAX_BYTES // _STATE_BYTES))  # floor of 4th root: 68


def cell_index(pos: Tensor, L: int) -> Tensor:
    """``pos: [..., 2]`` integer ``(x, y)`` -> ``[...]`` cell indices ``x * L + y``."""
    return pos[..., 0] * L + pos[..., 1]


def cell_position(cell: Tensor, L: int) -> Tensor:
    """``cell: [...]`` cell indices -> ``[..., 2]`` positions ``(x, y) = (cell // L, cell % L)``."""
    return torch.stack([torch.div(cell, L, rounding_mode="floor"), cell % L], dim=-1)


def message_index_to_symbols(index: Tensor, M: int) -> Tensor:
    """Map message indices ``0 .. 2^M - 1`` to BPSK words of ``M`` symbols, MSB first.

    Bit ``k`` of the word is ``(index >> (M - 1 - k)) & 1``, and bit 0 -> +1, bit 1 -> -1 (as
    :func:`effcomm.channels.bpsk`). This is how a discrete guide (a DQN over ``2^M`` messages)
    chooses a point of ``{-1, +1}^M``.

    Args:
        index: ``[...]`` integer tensor.
        M: number of channel uses.

    Returns:
        ``[..., M]`` float tensor of +-1.
    """
    shifts = torch.arange(M - 1, -1, -1, device=index.device)
    bits = (index.long().unsqueeze(-1) >> shifts) & 1  # [..., M]
    return 1.0 - 2.0 * bits.to(torch.float32)


def _move_tables(L: int) -> tuple[Tensor, Tensor]:
    """Next-cell tables: ``[L^2 * 16]`` for intended moves, ``[L^2 * 16 * 9]`` with noise.

    Entry ``cell * 16 + move`` is the cell after the intended move (the scout stays put when the
    move would leave the grid). Entry ``(cell * 16 + move) * 9 + k`` adds the noise displacement
    ``NEIGHBOURS[k]`` for ``k < 8`` (``k = 8``: no noise); a noise displacement that would leave
    the grid is dropped, the scout stays where the intended move put it.
    """
    xs, ys = torch.meshgrid(torch.arange(L), torch.arange(L), indexing="ij")
    pos = torch.stack([xs, ys], dim=-1).reshape(L * L, 1, 2)  # [L^2, 1, 2], row = cell
    target = pos + MOVES[None]  # [L^2, 16, 2]
    inside = ((target >= 0) & (target < L)).all(dim=-1, keepdim=True)
    target = torch.where(inside, target, pos)
    z = torch.cat([NEIGHBOURS, torch.zeros(1, 2, dtype=torch.long)])  # [9, 2]
    noisy = target[:, :, None, :] + z  # [L^2, 16, 9, 2]
    inside = ((noisy >= 0) & (noisy < L)).all(dim=-1, keepdim=True)
    noisy = torch.where(inside, noisy, target[:, :, None, :])
    return cell_index(target, L).reshape(-1), cell_index(noisy, L).reshape(-1)


class GuidedRobotVecEnv:
    """``num_envs`` guided-robot episodes stepped together; no Python loop over episodes.

    Args:
        num_envs: number of parallel episodes ``N >= 1``.
        L: grid side, ``2 <= L <= 68``: the tables indexed by the ``L^4`` states are
            bounded at 1 GiB.
        delta: transition-noise probability in [0, 1]: after the intended move the scout moves
            by a uniformly drawn :data:`NEIGHBOURS` displacement w.p. ``delta``.
        t_max: episode cap ``>= 1``; an episode still running after ``t_max`` steps is truncated.
        M: channel uses per message, ``>= 1``.
        channel: the link from guide to scout; ``None`` is :class:`~effcomm.channels.Noiseless`.
            Channels with memory keep one state per env, reset with the env's episodes.
        guide_inputs: ``"binary"``: messages must be +-1 words (BPSK), not checked, to keep the
            hot path short. ``"real"``: any real ``[N, M]``, power-normalised (paper eq.
            power_norm) before the channel. A binary-input channel (BSC) needs ``"binary"``.
        device: where all state lives.
        seed: seed of :attr:`generator`, the only source of randomness of the env and of the
            channel calls it makes (nondeterministic when ``None``).

    State (tensors are replaced by each step, never modified in place, so references stay valid):
        :attr:`scout_cell`, :attr:`treasure_cell`: ``[N]`` long cell indices (``x * L + y``);
        :attr:`scout_pos`, :attr:`treasure_pos`: ``[N, 2]`` long ``(x, y)``;
        :attr:`t`: ``[N]`` long, steps taken in the current episode.
        Internally the state is the pair id ``treasure_cell * L^2 + scout_cell``.

    Dynamics choice the paper leaves open: if the noise displacement would leave the grid it is
    dropped and the scout stays where its intended move put it (an intended move that would leave
    the grid leaves the scout in place, as in the paper).

    Example:
        >>> env = GuidedRobotVecEnv(4, seed=0)
        >>> obs = env.reset()
        >>> y = env.transmit(torch.ones(4, 7))
        >>> obs, reward, terminated, truncated, info = env.step(torch.zeros(4, dtype=torch.long))
        >>> obs.shape, reward.shape
        (torch.Size([4, 128]), torch.Size([4]))
    """

    num_moves: int = 16

    def __init__(
        self,
        num_envs: int,
        L: int = 8,
        delta: float = 0.0,
        t_max: int = 200,
        M: int = 7,
        channel: Channel | None = None,
        guide_inputs: Literal["binary", "real"] = "binary",
        device: str | torch.device = "cpu",
        seed: int | None = None,
    ) -> None:
        self.num_envs = check_int("num_envs", num_envs, 1)
        self.L = check_int("L", L, 2)
        if self.L > _L_MAX:
            need = self.L**4 * _STATE_BYTES / 2**30
            raise ValueError(
                f"L must be <= {_L_MAX}, got {L!r}: the tables indexed by the L^4 states take "
                f"about {_STATE_BYTES} bytes per state ({need:.3g} GiB here), bounded at 1 GiB"
            )
        self.delta = check_probability("delta", delta)
        self.t_max = check_int("t_max", t_max, 1)
        self.M = check_int("M", M, 1)
        if guide_inputs not in ("binary", "real"):
            raise ValueError(f"guide_inputs must be 'binary' or 'real', got {guide_inputs!r}")
        self.guide_inputs = guide_inputs
        channel = Noiseless() if channel is None else channel
        if not isinstance(channel, Channel):
            raise ValueError(f"channel must be an effcomm Channel or None, got {channel!r}")
        if guide_inputs == "real" and channel.binary_output:
            raise ValueError(
                f"guide_inputs='real' needs a real-input channel; {channel!r} takes +-1 symbols, "
                "use guide_inputs='binary'"
            )
        self.channel = channel
        self.device = torch.device(device)
        self.generator = torch.Generator(device=self.device)
        if seed is None:
            self.generator.seed()
        else:
            self.generator.manual_seed(check_int("seed", seed, 0))
        # A range check of the moves costs a host sync on accelerators; there it is skipped.
        self.check_moves = self.device.type == "cpu"
        self._build_tables()
        self._q = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        self.t = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        self._obs: Tensor | None = None

    def _build_tables(self) -> None:
        L2 = self.L * self.L
        self.obs_dim = 2 * L2
        self.num_pairs = L2 * (L2 - 1)
        dev = self.device
        move_table, noisy_table = _move_tables(self.L)
        cell_table = noisy_table if self.delta > 0 else move_table  # [L^2 * 16 (* 9)]
        per_cell = cell_table.numel() // L2
        q = torch.arange(L2 * L2)
        scout, treasure_off = q % L2, q - q % L2
        # Pair ids q = treasure * L^2 + scout with scout != treasure: a reset draws one uniformly.
        self._pairs = q[scout * L2 != treasure_off].to(dev)  # [L^2 (L^2 - 1)]
        self._hit = (scout * L2 == treasure_off).to(dev)  # [L^4] bool, scout on treasure
        self._cell_table = cell_table.to(dev)
        if L2 * L2 * per_cell <= _NEXT_TABLE_MAX_ENTRIES:
            # Next pair id for (q, move[, noise]): a step is one gather.
            nxt = treasure_off[:, None] + cell_table.view(L2, per_cell)[scout]  # [L^4, per_cell]
            self._next_table: Tensor | None = nxt.reshape(-1).to(dev)
        else:
            self._next_table = None
        if L2 * L2 * self.obs_dim * 4 <= _OBS_TABLE_MAX_BYTES:
            table = torch.zeros(L2 * L2, self.obs_dim)
            table[q, scout] = 1.0
            table[q, L2 + q // L2] = 1.0
            self._obs_table: Tensor | None = table.to(dev)  # [L^4, 2 L^2]
        else:
            self._obs_table = None
            self._eye = torch.eye(L2, device=dev)
        self._reward_hit = torch.tensor(10.0, device=dev)
        self._reward_miss = torch.tensor(-1.0, device=dev)

    # ----------------------------------------------------------------------------------- state
    @property
    def scout_cell(self) -> Tensor:
        """``[N]`` long cell indices ``x * L + y`` of the scouts."""
        return self._q % (self.L * self.L)

    @property
    def treasure_cell(self) -> Tensor:
        """``[N]`` long cell indices ``x * L + y`` of the treasures."""
        return torch.div(self._q, self.L * self.L, rounding_mode="floor")

    @property
    def scout_pos(self) -> Tensor:
        """``[N, 2]`` long ``(x, y)`` of the scouts."""
        return cell_position(self.scout_cell, self.L)

    @property
    def treasure_pos(self) -> Tensor:
        """``[N, 2]`` long ``(x, y)`` of the treasures."""
        return cell_position(self.treasure_cell, self.L)

    def cell_index(self, pos: Tensor) -> Tensor:
        """``[..., 2]`` positions -> ``[...]`` cell indices ``x * L + y``."""
        return cell_index(pos, self.L)

    def cell_position(self, cell: Tensor) -> Tensor:
        """``[...]`` cell indices -> ``[..., 2]`` positions."""
        return cell_position(cell, self.L)

    def set_state(
        self, scout_cell: Tensor, treasure_cell: Tensor, t: Tensor | None = None
    ) -> Tensor:
        """Put every env in a given state (e.g. to evaluate from chosen starts).

        Args:
            scout_cell: ``[N]`` cell indices of the scouts.
            treasure_cell: ``[N]`` cell indices of the treasures (may equal the scout's, though a
                reset never draws that).
            t: ``[N]`` steps already taken (default 0).

        Returns:
            ``[N, 2 L^2]`` guide observation of the new state.
        """
        L2 = self.L * self.L
        shape = (self.num_envs,)
        for name, c in (("scout_cell", scout_cell), ("treasure_cell", treasure_cell)):
            if c.shape != shape or c.dtype.is_floating_point or c.dtype == torch.bool:
                raise ValueError(f"{name} must be an integer tensor of shape {shape}")
            if bool(((c < 0) | (c >= L2)).any()):
                raise ValueError(f"{name} entries must be in [0, {L2 - 1}]")
        self._q = (treasure_cell.long() * L2 + scout_cell.long()).to(self.device)
        self.t = torch.zeros_like(self._q) if t is None else t.to(self.device, torch.long)
        self._obs = self._observe(self._q)
        return self._obs

    def _observe(self, q: Tensor) -> Tensor:
        """``[K]`` pair ids -> ``[K, 2 L^2]`` float32 one-hot ``[scout | treasure]``."""
        if self._obs_table is not None:
            return self._obs_table.index_select(0, q)
        L2 = self.L * self.L
        scout, treasure = q % L2, torch.div(q, L2, rounding_mode="floor")
        return torch.cat([self._eye.index_select(0, scout), self._eye.index_select(0, treasure)], 1)

    def _draw_pairs(self) -> Tensor:
        """``[N]`` pair ids, uniform over the pairs with scout != treasure."""
        r = torch.randint(
            0, self.num_pairs, (self.num_envs,), generator=self.generator, device=self.device
        )
        return self._pairs.index_select(0, r)

    # ------------------------------------------------------------------------------------ API
    def reset(self, seed: int | None = None) -> Tensor:
        """Start new episodes in every env.

        Args:
            seed: if given, re-seeds :attr:`generator` first.

        Returns:
            ``[N, 2 L^2]`` float32 guide observation: one-hot scout cell, then one-hot treasure
            cell. Start and treasure are uniform over distinct pairs.
        """
        if seed is not None:
            self.generator.manual_seed(check_int("seed", seed, 0))
        self._q = self._draw_pairs()
        self.t = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        self.channel.reset()
        self._obs = self._observe(self._q)
        return self._obs

    def observe_guide(self) -> Tensor:
        """``[N, 2 L^2]`` float32 guide observation of the current state."""
        if self._obs is None:
            raise RuntimeError("call reset() before observe_guide()")
        return self._obs

    def transmit(self, message: Tensor) -> Tensor:
        """Send the guide's messages through the channel: the scout's observation.

        Args:
            message: ``[N, M]``; +-1 words for ``guide_inputs="binary"``, any real values for
                ``"real"`` (power-normalised here to ``||x||^2 = M``).

        Returns:
            ``[N, M]`` float channel output.
        """
        if message.shape != (self.num_envs, self.M):
            raise ValueError(
                f"message must have shape ({self.num_envs}, {self.M}) = (num_envs, M), "
                f"got {tuple(message.shape)}"
            )
        if not message.dtype.is_floating_point:
            message = message.to(torch.float32)
        if self.guide_inputs == "real":
            message = power_normalize(message)
        return self.channel(message, generator=self.generator)

    def _next_pair(self, q: Tensor, move: Tensor) -> Tensor:
        """``[N]`` pair ids and moves -> ``[N]`` pair ids after the move and the noise."""
        if self.delta > 0.0:
            # One uniform per env decides both whether and where noise pushes: given r < delta,
            # floor(8 r / delta) is uniform on 0..7; r >= delta gives column 8, "no noise".
            r = torch.rand(self.num_envs, generator=self.generator, device=self.device)
            k = r.mul_(8.0 / self.delta).long().clamp_(max=8)
        if self._next_table is not None:
            flat = torch.add(move, q, alpha=self.num_moves)  # q * 16 + move
            if self.delta > 0.0:
                flat = flat.mul_(9).add_(k)
            return self._next_table.index_select(0, flat)
        scout = q % (self.L * self.L)
        flat = torch.add(move, scout, alpha=self.num_moves)  # cell * 16 + move
        if self.delta > 0.0:
            flat = flat.mul_(9).add_(k)
        return q - scout + self._cell_table.index_select(0, flat)

    def step(self, move: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor, dict[str, Tensor]]:
        """Move every scout, reward, and reset the finished episodes.

        Args:
            move: ``[N]`` integer move indices in ``0..15`` (rows of :data:`MOVES`). On CPU an
                out-of-range move raises ``ValueError``; on other devices it is not checked.

        Returns:
            ``obs``: ``[N, 2 L^2]`` float32 guide observation (of the new episode where done);
            ``reward``: ``[N]`` float32, +10 on the treasure, else -1;
            ``terminated``: ``[N]`` bool, the scout reached the treasure;
            ``truncated``: ``[N]`` bool, ``t == t_max`` and not terminated;
            ``info``: ``"final_observation"`` ``[N, 2 L^2]`` (the observation after the move,
            before any reset; meaningful where done), ``"episode_length"`` ``[N]`` long (length
            of the episodes that ended, 0 elsewhere).
        """
        if (
            move.shape != (self.num_envs,)
            or move.dtype.is_floating_point
            or move.dtype == torch.bool
        ):
            raise ValueError(
                f"move must be an integer tensor of shape ({self.num_envs},), got "
                f"{move.dtype} {tuple(move.shape)}"
            )
        if self.check_moves:
            lo, hi = torch.aminmax(move)
            if lo < 0 or hi >= self.num_moves:
                raise ValueError(f"move entries must be in [0, {self.num_moves - 1}]")
        q = self._next_pair(self._q, move.to(self.device, torch.long))
        terminated = self._hit.index_select(0, q)
        reward = torch.where(terminated, self._reward_hit, self._reward_miss)
        t = self.t + 1
        hit_cap = t >= self.t_max
        truncated = hit_cap > terminated  # bool: cap reached and not terminated
        done = hit_cap | terminated
        episode_length = t * done
        # Same-step autoreset: new pairs are drawn for all envs and kept where done, so there is
        # no data-dependent branch and no host sync.
        self._q = torch.where(done, self._draw_pairs(), q)
        self.t = t.masked_fill(done, 0)
        self.channel.reset(done, self.generator)
        # Two gathers: measured faster than one [2N, 2 L^2] gather, whose large allocation
        # page-faults on every step.
        final_obs = self._observe(q)
        self._obs = self._observe(self._q)
        info = {"final_observation": final_obs, "episode_length": episode_length}
        return self._obs, reward, terminated, truncated, info

    def __repr__(self) -> str:
        return (
            f"GuidedRobotVecEnv(num_envs={self.num_envs}, L={self.L}, delta={self.delta}, "
            f"t_max={self.t_max}, M={self.M}, channel={self.channel!r}, "
            f"guide_inputs={self.guide_inputs!r}, device={str(self.device)!r})"
        )

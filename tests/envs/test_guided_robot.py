"""GuidedRobotVecEnv against a plain single-episode Python reference of the paper's dynamics."""

from __future__ import annotations

import math

import pytest
import torch

from effcomm.channels import AWGN, BSC, BurstNoise, Channel, Noiseless
from effcomm.envs import (
    MOVES,
    NEIGHBOURS,
    GuidedRobotVecEnv,
    cell_index,
    cell_position,
    guided_robot,
    message_index_to_symbols,
)

# The action set and noise set as printed in the paper, typed again here (not imported) so that a
# wrong table in the package fails the tests.
PAPER_MOVES = [
    (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1),
    (2, 0), (-2, 0), (0, 2), (0, -2), (2, 2), (-2, 2), (-2, -2), (2, -2),
]  # fmt: skip
PAPER_NOISE = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (0, -1), (-1, -1), (1, -1)]


@pytest.fixture(params=["tables", "arithmetic"])
def path(request, monkeypatch):
    """Run a test on both implementations of a step: state-indexed tables (small L) and the
    arithmetic fallback used when the tables would be too large (forced here by zero limits)."""
    if request.param == "arithmetic":
        monkeypatch.setattr(guided_robot, "_NEXT_TABLE_MAX_ENTRIES", 0)
        monkeypatch.setattr(guided_robot, "_OBS_TABLE_MAX_BYTES", 0)
    return request.param


def check_path(env: GuidedRobotVecEnv, path: str) -> None:
    assert (env._next_table is None) == (path == "arithmetic")
    assert (env._obs_table is None) == (path == "arithmetic")


class RefGuidedRobot:
    """One episode of the guided robot, plain Python, positions as (x, y) tuples."""

    def __init__(self, L: int, scout: tuple[int, int], treasure: tuple[int, int], t_max: int):
        self.L, self.scout, self.treasure, self.t_max, self.t = L, scout, treasure, t_max, 0

    def inside(self, x: int, y: int) -> bool:
        return 0 <= x < self.L and 0 <= y < self.L

    def next_position(self, move: int, noise: int | None = None) -> tuple[int, int]:
        x, y = self.scout
        dx, dy = PAPER_MOVES[move]
        if self.inside(x + dx, y + dy):  # an off-grid move leaves the scout in place
            x, y = x + dx, y + dy
        if noise is not None:
            zx, zy = PAPER_NOISE[noise]
            if self.inside(x + zx, y + zy):  # our choice: off-grid noise is dropped
                x, y = x + zx, y + zy
        return x, y

    def step(self, move: int, noise: int | None = None) -> tuple[float, bool, bool]:
        self.scout = self.next_position(move, noise)
        self.t += 1
        terminated = self.scout == self.treasure
        truncated = not terminated and self.t >= self.t_max
        return (10.0 if terminated else -1.0), terminated, truncated


def decode(obs: torch.Tensor, L: int) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """``[N, 2 L^2]`` one-hot observations -> [(scout (x, y), treasure (x, y))] per env."""
    L2 = L * L
    assert obs.shape[1] == 2 * L2
    assert torch.equal(obs.sum(1), torch.full((obs.shape[0],), 2.0)), "two ones per row"
    assert torch.equal(obs[:, :L2].sum(1), torch.ones(obs.shape[0])), "one scout cell"
    s, g = obs[:, :L2].argmax(1), obs[:, L2:].argmax(1)
    return [((a // L, a % L), (b // L, b % L)) for a, b in zip(s.tolist(), g.tolist(), strict=True)]


def test_moves_and_neighbours_are_the_papers():
    assert MOVES.dtype == torch.long and MOVES.shape == (16, 2)
    assert [tuple(m) for m in MOVES.tolist()] == PAPER_MOVES
    assert NEIGHBOURS.shape == (8, 2)
    assert [tuple(z) for z in NEIGHBOURS.tolist()] == PAPER_NOISE


def test_cell_index_convention():
    L = 5
    pos = torch.tensor([[0, 0], [0, 1], [1, 0], [4, 3]])
    assert cell_index(pos, L).tolist() == [0, 1, 5, 23]  # cell = x * L + y
    cells = torch.arange(L * L)
    assert torch.equal(cell_index(cell_position(cells, L), L), cells)
    env = GuidedRobotVecEnv(2, L=L, seed=0)
    obs = env.set_state(torch.tensor([1, 23]), torch.tensor([5, 0]))
    assert obs[0, 1] == 1 and obs[0, L * L + 5] == 1  # one-hot index = cell
    assert env.scout_pos.tolist() == [[0, 1], [4, 3]]
    assert env.treasure_pos.tolist() == [[1, 0], [0, 0]]
    assert env.scout_cell.tolist() == [1, 23] and env.treasure_cell.tolist() == [5, 0]


@pytest.mark.parametrize("L", [2, 3, 8])
def test_every_cell_and_move_matches_reference(L, path):
    """All (cell, move) pairs in one batch, delta = 0: off-grid moves leave the scout in place."""
    L2 = L * L
    cells = torch.arange(L2).repeat_interleave(16)
    moves = torch.arange(16).repeat(L2)
    env = GuidedRobotVecEnv(L2 * 16, L=L, seed=0)
    check_path(env, path)
    treasure = (cells + 1) % L2  # any treasure; compare positions through final_observation
    env.set_state(cells, treasure)
    _, reward, terminated, _, info = env.step(moves)
    got = decode(info["final_observation"], L)
    for i, (c, m, g) in enumerate(
        zip(cells.tolist(), moves.tolist(), treasure.tolist(), strict=True)
    ):
        ref = RefGuidedRobot(L, (c // L, c % L), (g // L, g % L), t_max=200)
        r, term, _ = ref.step(m)
        assert got[i][0] == ref.scout, (c, m)
        assert (reward[i].item(), bool(terminated[i])) == (r, term)
    # Spot checks of the rule itself (not only agreement with the reference).
    if L == 8:
        i = 0 * 16 + 1  # cell (0, 0), move [-1, 0] leaves the grid
        assert got[i][0] == (0, 0)
        i = (7 * 8 + 6) * 16 + 12  # cell (7, 6), move [2, 2] leaves the grid
        assert got[i][0] == (7, 6)


def test_trajectories_match_reference_delta0(path):
    """Many parallel episodes, random moves, auto-resets: identical to the reference."""
    L, N, T, t_max = 5, 256, 60, 12
    env = GuidedRobotVecEnv(N, L=L, t_max=t_max, seed=3)
    check_path(env, path)
    obs = env.reset()
    refs = [RefGuidedRobot(L, s, g, t_max) for s, g in decode(obs, L)]
    g = torch.Generator().manual_seed(0)
    n_term = n_trunc = 0
    for _ in range(T):
        moves = torch.randint(0, 16, (N,), generator=g)
        obs, reward, terminated, truncated, info = env.step(moves)
        finals, news = decode(info["final_observation"], L), decode(obs, L)
        for i, ref in enumerate(refs):
            t_before = ref.t
            r, term, trunc = ref.step(int(moves[i]))
            assert finals[i] == (ref.scout, ref.treasure)
            assert reward[i].item() == r
            assert bool(terminated[i]) == term and bool(truncated[i]) == trunc
            if term or trunc:
                assert int(info["episode_length"][i]) == t_before + 1
                assert int(env.t[i]) == 0
                refs[i] = RefGuidedRobot(L, *news[i], t_max)
            else:
                assert int(info["episode_length"][i]) == 0
                assert news[i] == finals[i]
                assert int(env.t[i]) == ref.t
        n_term += int(terminated.sum())
        n_trunc += int(truncated.sum())
    assert n_term > 100 and n_trunc > 100  # both kinds of episode end were exercised


def test_transition_noise_distribution(path):
    """delta > 0: next-cell frequencies within 5 standard errors of the exact distribution.

    From each start the exact law is (1 - delta) on the intended cell plus delta / 8 on each
    noise outcome (off-grid noise outcomes fold into the intended cell), computed with the
    reference. N = 60,000 draws per start; a cell with probability p has standard error
    sqrt(p (1 - p) / N), at most 0.002.
    """
    L, delta, N = 8, 0.4, 60_000
    starts = [((0, 3), 2), ((4, 4), 12), ((0, 0), 1)]  # edge, interior, off-grid move at corner
    env = GuidedRobotVecEnv(N * len(starts), L=L, delta=delta, seed=11)
    check_path(env, path)
    scout = torch.tensor([s[0] * L + s[1] for s, _ in starts]).repeat_interleave(N)
    moves = torch.tensor([m for _, m in starts]).repeat_interleave(N)
    env.set_state(scout, torch.full_like(scout, 7 * L + 0))  # treasure at (7, 0), unreachable
    _, _, terminated, _, info = env.step(moves)
    assert not terminated.any()
    final = info["final_observation"][:, : L * L].argmax(1).view(len(starts), N)
    for j, (start, move) in enumerate(starts):
        ref = RefGuidedRobot(L, start, (7, 0), t_max=200)
        exact = torch.zeros(L * L, dtype=torch.float64)
        x, y = ref.next_position(move)
        exact[x * L + y] += 1 - delta
        for k in range(8):
            x, y = ref.next_position(move, k)
            exact[x * L + y] += delta / 8
        freq = torch.bincount(final[j], minlength=L * L).double() / N
        se = (exact * (1 - exact) / N).sqrt()
        assert ((freq - exact).abs() <= 5 * se + 1e-12).all(), (start, move)
    # The edge start really has off-grid noise outcomes folded in: P(intended) > 1 - delta.
    assert (final[0] == 0 * L + 4).double().mean() > 1 - delta + 3 * delta / 8 - 0.01


def test_noise_one_always_moves_off_intended_cell_in_interior():
    env = GuidedRobotVecEnv(4000, delta=1.0, seed=0)
    c = torch.full((4000,), 3 * 8 + 3)
    env.set_state(c, torch.zeros_like(c))
    _, _, _, _, info = env.step(torch.zeros(4000, dtype=torch.long))  # intended (4, 3)
    final = info["final_observation"][:, :64].argmax(1)
    assert not (final == 4 * 8 + 3).any()
    assert len(set(final.tolist())) == 8


def test_reward_termination_truncation_and_autoreset():
    L, t_max = 8, 3
    env = GuidedRobotVecEnv(3, L=L, t_max=t_max, seed=0)
    # env 0: one step from the treasure; env 1: stuck against the wall, far from it;
    # env 2: reaches the treasure exactly at t = t_max (terminated, not truncated).
    scout = torch.tensor([0 * L + 0, 0 * L + 0, 2 * L + 2])
    treasure = torch.tensor([1 * L + 0, 7 * L + 7, 3 * L + 3])
    env.set_state(scout, treasure, t=torch.tensor([0, 0, t_max - 1]))
    obs, reward, terminated, truncated, info = env.step(torch.tensor([0, 1, 4]))
    assert reward.tolist() == [10.0, -1.0, 10.0] and reward.dtype == torch.float32
    assert terminated.tolist() == [True, False, True]
    assert truncated.tolist() == [False, False, False]
    assert info["episode_length"].tolist() == [1, 0, t_max]
    assert env.t.tolist() == [0, 1, 0]
    finals, news = decode(info["final_observation"], L), decode(obs, L)
    assert finals[0] == ((1, 0), (1, 0)) and finals[2] == ((3, 3), (3, 3))
    assert news[1] == finals[1] == ((0, 0), (7, 7))
    for i in (0, 2):
        assert news[i][0] != news[i][1]  # a fresh episode, start != treasure
    assert torch.equal(env.observe_guide(), obs)
    # Env 1 stays against the wall: truncated after t_max steps, not before.
    for step in (2, 3):
        obs, reward, terminated, truncated, info = env.step(torch.tensor([0, 1, 0]))
        assert reward[1] == -1.0 and not terminated[1]
        assert bool(truncated[1]) == (step == t_max)
    assert info["episode_length"][1] == t_max and env.t[1] == 0
    assert decode(info["final_observation"], L)[1] == ((0, 0), (7, 7))


def test_start_and_treasure_uniform_over_distinct_pairs():
    """L = 3: 72 distinct pairs, 72,000 resets; chi-square (71 dof, mean 71, sd 11.9) < 71 + 5 sd.

    L = 8: each of the 64 cells within 5 standard errors of 1/64 for scout and treasure.
    """
    L, N = 3, 72_000
    env = GuidedRobotVecEnv(N, L=L, seed=5)
    env.reset()
    s, g = env.scout_cell, env.treasure_cell
    assert not (s == g).any()
    counts = torch.bincount(g * 9 + s, minlength=81).double()
    counts = counts[(torch.arange(81) // 9) != (torch.arange(81) % 9)]
    expected = N / 72
    chi2 = ((counts - expected) ** 2 / expected).sum().item()
    assert chi2 < 71 + 5 * math.sqrt(2 * 71)
    # The auto-reset draws the same law: every env finishes in one step with t_max = 1.
    env2 = GuidedRobotVecEnv(N, L=L, t_max=1, seed=6)
    env2.reset()
    env2.step(torch.zeros(N, dtype=torch.long))
    s2, g2 = env2.scout_cell, env2.treasure_cell
    assert not (s2 == g2).any()
    counts2 = torch.bincount(g2 * 9 + s2, minlength=81).double()
    counts2 = counts2[(torch.arange(81) // 9) != (torch.arange(81) % 9)]
    assert ((counts2 - expected) ** 2 / expected).sum().item() < 71 + 5 * math.sqrt(2 * 71)

    L, N = 8, 64_000
    env = GuidedRobotVecEnv(N, L=L, seed=7)
    env.reset()
    se = math.sqrt(N * (1 / 64) * (63 / 64))
    for cells in (env.scout_cell, env.treasure_cell):
        assert ((torch.bincount(cells, minlength=64).double() - N / 64).abs() < 5 * se).all()


def test_real_inputs_are_power_normalised():
    M = 7
    env = GuidedRobotVecEnv(64, M=M, guide_inputs="real", seed=0)
    env.reset()
    x = torch.randn(64, M, generator=torch.Generator().manual_seed(0)) * 3.7
    y = env.transmit(x)  # noiseless: y is what entered the channel
    assert torch.allclose(y.pow(2).sum(1), torch.full((64,), float(M)), rtol=1e-5)
    assert torch.allclose(y, x * math.sqrt(M) / x.norm(dim=1, keepdim=True), rtol=1e-5)
    binary = GuidedRobotVecEnv(2, M=3, seed=0)
    words = torch.tensor([[1.0, -1.0, 1.0], [-1.0, -1.0, -1.0]])
    assert torch.equal(binary.transmit(words), words)


def test_channel_uses_env_generator_and_statistics():
    """The channel draws from the env's generator: channel seeds do not matter, env seeds do.

    AWGN at 10 dB: the noise variance 0.1 is estimated from 4096 * 7 samples within 5%
    (relative standard error sqrt(2 / 28672) = 0.84%).
    """
    outs = []
    for ch_seed in (1, 2):
        env = GuidedRobotVecEnv(4096, channel=AWGN(10.0, seed=ch_seed), seed=0)
        env.reset()
        outs.append(env.transmit(torch.ones(4096, 7)))
    assert torch.equal(outs[0], outs[1])
    var = (outs[0] - 1).pow(2).mean().item()
    assert abs(var - 0.1) < 0.05 * 0.1
    env = GuidedRobotVecEnv(4096, channel=BSC(0.2), seed=0)
    env.reset()
    flips = (env.transmit(torch.ones(4096, 7)) < 0).double().mean().item()
    assert abs(flips - 0.2) < 5 * math.sqrt(0.2 * 0.8 / (4096 * 7))


def test_seeded_determinism():
    def run(seed: int) -> list[torch.Tensor]:
        env = GuidedRobotVecEnv(
            32,
            L=6,
            delta=0.2,
            t_max=9,
            channel=BurstNoise(5.0, 0.3),
            guide_inputs="real",
            seed=seed,
        )
        out = [env.reset()]
        g = torch.Generator().manual_seed(1)
        for _ in range(25):
            out.append(env.transmit(torch.randn(32, 7, generator=g)))
            obs, r, term, trunc, info = env.step(torch.randint(0, 16, (32,), generator=g))
            out += [obs, r, term, trunc, info["final_observation"], info["episode_length"]]
        return out

    a, b, c = run(4), run(4), run(5)
    assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(torch.equal(x, y) for x, y in zip(a, c, strict=True))
    env = GuidedRobotVecEnv(16, seed=None)
    assert torch.equal(env.reset(seed=9), env.reset(seed=9))


class SpyChannel(Channel):
    """Noiseless channel that records its calls."""

    memoryless = False

    def __init__(self) -> None:
        super().__init__()
        self.resets: list[torch.Tensor | None] = []
        self.inputs: list[torch.Tensor] = []

    def forward(self, x, generator=None):
        assert generator is not None, "the env must pass its generator"
        self.inputs.append(x.clone())
        return x

    def reset(self, mask=None, generator=None):
        self.resets.append(None if mask is None else mask.clone())

    @property
    def snr_db(self) -> float:
        return math.inf


def test_channel_reset_on_reset_and_on_done_envs():
    spy = SpyChannel()
    env = GuidedRobotVecEnv(3, L=8, t_max=2, channel=spy, seed=0)
    env.reset()
    assert spy.resets == [None]
    env.set_state(torch.tensor([0, 0, 20]), torch.tensor([1, 63, 63]))
    _, _, terminated, truncated, _ = env.step(torch.tensor([2, 1, 1]))
    assert spy.resets[-1].tolist() == (terminated | truncated).tolist() == [True, False, False]
    _, _, terminated, truncated, _ = env.step(torch.tensor([2, 1, 1]))
    assert spy.resets[-1][1:].tolist() == [True, True]  # t_max reached (env 0: a new episode)


def test_burst_noise_state_reset_on_done_envs_only():
    """BurstNoise keeps one Markov state per env; done envs get fresh stationary states."""
    N, M = 2000, 32
    ch = BurstNoise(20.0, p_b=0.5, p_lh=0.0, p_hh=1.0)  # absorbing: states never change alone
    env = GuidedRobotVecEnv(N, M=M, t_max=1000, channel=ch, seed=0)
    env.reset()
    env.transmit(torch.ones(N, M))
    ch._state = torch.ones(N, dtype=torch.bool)  # force every link into the high state
    half = torch.arange(N) < N // 2
    env.set_state(torch.where(half, 0, 20), torch.where(half, 1, 63))  # first half terminates
    _, _, terminated, _, _ = env.step(torch.full((N,), 2))
    assert torch.equal(terminated, half)
    # Stationary P(high) is 0 for this chain: the done links are low now, the others still high.
    assert torch.equal(ch._state, ~half)
    y = env.transmit(torch.ones(N, M))
    noise_var = (y - 1).pow(2).mean(1)  # per link, from M = 32 samples
    assert (noise_var[~half] > 1.0).all()  # high: 4.01; P(chi2_32 < 8) is about 1e-6
    assert (noise_var[half] < 0.1).all()  # low, 20 dB: 0.01


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"num_envs": 0}, "num_envs"),
        ({"num_envs": 2.5}, "num_envs"),
        ({"L": 1}, "L"),
        ({"L": True}, "L"),
        ({"delta": -0.1}, "delta"),
        ({"delta": 1.5}, "delta"),
        ({"delta": float("nan")}, "delta"),
        ({"t_max": 0}, "t_max"),
        ({"M": 0}, "M"),
        ({"guide_inputs": "bpsk"}, "guide_inputs"),
        ({"channel": "awgn"}, "channel"),
        ({"channel": BSC(0.1), "guide_inputs": "real"}, "guide_inputs"),
        ({"seed": -1}, "seed"),
    ],
)
def test_parameter_validation(kwargs, name):
    args = {"num_envs": 2, **kwargs}
    with pytest.raises(ValueError, match=name):
        GuidedRobotVecEnv(**args)


@pytest.mark.parametrize("L", [69, 10**6])
def test_L_is_bounded_by_the_memory_of_the_state_tables(L):
    # L = 10**6 used to ask the allocator for terabytes; the bound names the 1 GiB it keeps to.
    with pytest.raises(ValueError, match=r"^L must be <= 68, got .*bytes per state .*1 GiB$"):
        GuidedRobotVecEnv(1, L=L)


def test_call_validation():
    env = GuidedRobotVecEnv(4, M=5, seed=0)
    env.reset()
    with pytest.raises(ValueError, match="message"):
        env.transmit(torch.ones(4, 7))
    with pytest.raises(ValueError, match="message"):
        env.transmit(torch.ones(3, 5))
    with pytest.raises(ValueError, match="move"):
        env.step(torch.tensor([0, 1, 2, 16]))
    with pytest.raises(ValueError, match="move"):
        env.step(torch.tensor([0, -1, 2, 3]))
    with pytest.raises(ValueError, match="move"):
        env.step(torch.zeros(4))  # float moves
    with pytest.raises(ValueError, match="move"):
        env.step(torch.zeros(5, dtype=torch.long))
    with pytest.raises(ValueError, match="scout_cell"):
        env.set_state(torch.tensor([0, 1, 2, 64]), torch.zeros(4, dtype=torch.long))
    with pytest.raises(RuntimeError):
        GuidedRobotVecEnv(1).observe_guide()


def test_message_index_to_symbols():
    M = 4
    words = message_index_to_symbols(torch.arange(2**M), M)
    assert words.shape == (16, M)
    assert words[0].tolist() == [1.0] * 4
    assert words[1].tolist() == [1.0, 1.0, 1.0, -1.0]  # most significant bit first
    assert words[8].tolist() == [-1.0, 1.0, 1.0, 1.0]
    assert len({tuple(w) for w in words.tolist()}) == 16


def test_noiseless_default_and_repr():
    env = GuidedRobotVecEnv(1)
    assert isinstance(env.channel, Noiseless)
    assert "GuidedRobotVecEnv(num_envs=1" in repr(env)

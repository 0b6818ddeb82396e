"""Training the channel-coding learners: recipes per fidelity, the training loop and the
trained code (paper, Section "Joint Channel Coding and Modulation", Algorithm "channel_coding").

The paper plays one episode at a time; here every step plays ``batch_size`` one-step episodes
at once in a :class:`~effcomm.envs.channel_coding.ChannelCodingVecEnv` (``batch_size = 1`` is the
paper's case), so there is no Python loop over episodes. Episode counts (the convergence
figure's Step column) are one-step episodes played, including the receiver phase of
REINFORCE / A2C.

Example:
    >>> code = train_channel_code("ae", 5.0, episodes=2_000, batch_size=500, seed=0)
    >>> code.codebook().shape
    torch.Size([16, 7])
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import torch
from torch import Tensor
from torch.nn import functional as F  # noqa: N812

from effcomm.agents.coding import (
    SCHEDULES,
    A2CConfig,
    AEConfig,
    AELearner,
    CodingConfig,
    CodingDDPGConfig,
    CodingLearner,
    DDPGLearner,
    Receiver,
    ReinforceConfig,
    ReinforceLearner,
    Transmitter,
)
from effcomm.baselines.bler import simulate_bler
from effcomm.channels import AWGN, Channel
from effcomm.checks import check_python_int
from effcomm.codes import Hamming74
from effcomm.envs.channel_coding import ChannelCodingVecEnv
from effcomm.fidelity import Fidelity, get_fidelity
from effcomm.runs import Checkpointer, MetricsLog, capture_state, restore_state
from effcomm.seeding import sub_seed

__all__ = [
    "COLUMNS",
    "DEFAULT_TRAIN_SNR_DB",
    "METHODS",
    "REVISION",
    "TrainedCode",
    "codebook_summary",
    "default_config",
    "hamming_codebook_summary",
    "train_channel_code",
]

#: method name -> (config class, learner class).
METHODS: dict[str, tuple[type[CodingConfig], type[CodingLearner]]] = {
    "ddpg": (CodingDDPGConfig, DDPGLearner),
    "reinforce": (ReinforceConfig, ReinforceLearner),
    "a2c": (A2CConfig, ReinforceLearner),
    "ae": (AEConfig, AELearner),
}

#: method name -> its CSV column.
COLUMNS: dict[str, str] = {
    "ddpg": "DDPG",
    "reinforce": "REINFORCE",
    "a2c": "A2C",
    "ae": "AE (KNOWN CHANNEL)",
}

#: The training SNRs of one model per column: the figures' whole 0..5 dB grid, cycled step by
#: step, so one model serves every evaluation SNR (studies/README.md, "Choices of the
#: channel-coding trainer").
DEFAULT_TRAIN_SNR_DB: tuple[float, ...] = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)


#: Raise it in the change that alters what this trainer computes (see
#: ``effcomm.train.guided_robot.JOINT_REVISION``).
#: 2 (2026-12-17): REINFORCE and A2C follow the paper's schedule at every fidelity (one
#: perturbed batch per step for both updates; at `paper` a 100K transmitter replay) instead of
#: Aoudia & Hoydis' alternating phases, which are the opt-in ``(ALTERNATING)`` columns.
REVISION = 2


def default_config(
    method: str, fidelity: str | Fidelity = "default", schedule: str = "paper"
) -> CodingConfig:
    """The hyperparameters of ``method`` at ``fidelity`` (its
    :attr:`~effcomm.fidelity.Fidelity.coding` budget).

    REINFORCE and A2C follow the paper's schedule at every fidelity (``schedule="paper"``: each
    episode is played once, with the perturbed transmitter, and both networks update from it);
    ``schedule="alternating"`` gives Aoudia & Hoydis' alternating receiver and transmitter
    phases instead, the opt-in ``(ALTERNATING)`` columns (other methods take "paper" only).

    ``paper`` keeps the paper's N(0, 0.01^2) initialisation, constant learning rate and 100K
    replays with minibatches of 128 (REINFORCE / A2C on the paper's schedule: a transmitter
    replay too). ``quick`` and ``default`` use what trains in large batches
    (studies/README.md, "Choices of the channel-coding trainer"): PyTorch's default
    initialisation (the paper's leaves the codewords collapsed for a long time), cosine decay of
    the learning rate to a tenth, the receiver on the episodes just played, and for DDPG a 200K
    critic replay with 4 critic updates per step and an exploration std that decays over a
    twentieth of the budget.
    """
    cfg_cls, _ = _method(method)
    budget = get_fidelity(fidelity).coding
    cfg = cfg_cls()
    if schedule not in SCHEDULES:
        raise ValueError(f"schedule must be one of {SCHEDULES}, got {schedule!r}")
    if schedule != "paper" and not isinstance(cfg, ReinforceConfig):
        raise ValueError(f"schedule={schedule!r} is REINFORCE's and A2C's, not {method!r}'s")
    if isinstance(cfg, ReinforceConfig):
        cfg = replace(cfg, schedule=schedule)
    if not budget.large_batch:
        cfg = replace(cfg, receiver_replay=100_000, replay_batch=128)
        if isinstance(cfg, CodingDDPGConfig):
            cfg = replace(cfg, critic_replay=100_000, exploration_decay=1_000.0)
        if isinstance(cfg, ReinforceConfig) and schedule == "paper":
            cfg = replace(cfg, transmitter_replay=100_000)
        return cfg
    cfg = replace(cfg, init_std=None, lr_final_ratio=0.1)
    if isinstance(cfg, CodingDDPGConfig):
        cfg = replace(
            cfg, critic_replay=200_000, critic_steps=4, exploration_decay=budget.episodes / 20
        )
    return cfg


def _method(method: str) -> tuple[type[CodingConfig], type[CodingLearner]]:
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    return METHODS[method]


def _pairwise_distances(codebook: Tensor) -> Tensor:
    c = codebook.to(torch.float64)
    d = torch.cdist(c, c)
    iu = torch.triu_indices(c.shape[0], c.shape[0], offset=1)
    return d[iu[0], iu[1]]


def codebook_summary(codebook: Tensor) -> dict[str, float]:
    """Euclidean pairwise distances of a code: ``[K, M]`` -> ``{min_distance, mean_distance}``.

    Over the ``K (K - 1) / 2`` distinct pairs; compare with :func:`hamming_codebook_summary`
    (BPSK Hamming(7,4): min ``sqrt(12)``, mean ``(7 sqrt(12) + 7 sqrt(16) + sqrt(28)) / 15``).
    """
    if codebook.dim() != 2 or codebook.shape[0] < 2:
        raise ValueError(f"codebook must be [K >= 2, M], got {tuple(codebook.shape)}")
    d = _pairwise_distances(codebook)
    return {"min_distance": float(d.min()), "mean_distance": float(d.mean())}


def hamming_codebook_summary() -> dict[str, float]:
    """:func:`codebook_summary` of BPSK Hamming(7,4) (the same power, 1 per channel use)."""
    return codebook_summary(Hamming74().symbols)


class TrainedCode:
    """A trained transmitter/receiver pair: the learned code and its decoder.

    Args:
        transmitter, receiver: the networks (moved to eval mode, frozen).
        method: ``"ddpg" | "reinforce" | "a2c" | "ae"``.
        config: the hyperparameters it was trained with.
        train_snr_db: the training SNR(s).
        episodes: one-step episodes played in training.
        history: ``[(episodes, BLER at eval_snr_db)]`` along training.
        wall_time_s: training wall time (seconds, without the history's evaluations).
    """

    def __init__(
        self,
        transmitter: Transmitter,
        receiver: Receiver,
        method: str,
        config: CodingConfig,
        train_snr_db: tuple[float, ...],
        episodes: int = 0,
        history: list[tuple[int, float]] | None = None,
        wall_time_s: float = 0.0,
    ) -> None:
        self.transmitter = transmitter.eval().requires_grad_(False)
        self.receiver = receiver.eval().requires_grad_(False)
        self.method = method
        self.config = config
        self.train_snr_db = train_snr_db
        self.episodes = episodes
        self.history = list(history or [])
        self.wall_time_s = wall_time_s
        self._refresh()

    def _refresh(self) -> None:
        # The encoder is a 16-entry table and the decoder three F.linear calls on cached weights:
        # no nn.Module dispatch on the hot path.
        self._table = self.transmitter.codebook().contiguous()  # [K, M]
        self._layers = [
            (m.weight.detach(), m.bias.detach())
            for m in self.receiver.net
            if isinstance(m, torch.nn.Linear)
        ]

    @property
    def device(self) -> torch.device:
        return self._table.device

    def modulate(self, m: Tensor) -> Tensor:
        """Message integers ``[B]`` -> power-normalised channel inputs ``[B, M]``."""
        return self._table[m]

    def decode(self, y: Tensor) -> Tensor:
        """Channel outputs ``[B, M]`` -> decided messages ``[B]`` (arg-max of the logits)."""
        with torch.inference_mode():
            h = y
            last = len(self._layers) - 1
            for i, (w, b) in enumerate(self._layers):
                h = F.linear(h, w, b)
                if i < last:
                    h = torch.relu_(h)
            return h.argmax(-1)

    def log_probs(self, y: Tensor) -> Tensor:
        """Receiver log-probabilities ``[B, M] -> [B, K]``."""
        with torch.inference_mode():
            return self.receiver.log_probs(y)

    def codebook(self) -> Tensor:
        """``[K, M]``: the channel input of every message (``||x||^2 = M``)."""
        return self._table.clone()

    def summary(self) -> dict[str, float]:
        """:func:`codebook_summary` of :meth:`codebook`."""
        return codebook_summary(self._table)

    def state_dict(self) -> dict:
        """Networks, method, hyperparameters, training SNRs and history (``torch.save``-able)."""
        return {
            "method": self.method,
            "config": self.config.as_dict(),
            "train_snr_db": list(self.train_snr_db),
            "episodes": self.episodes,
            "history": [list(h) for h in self.history],
            "wall_time_s": self.wall_time_s,
            "transmitter": self.transmitter.state_dict(),
            "receiver": self.receiver.state_dict(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Load a :meth:`state_dict` into networks of the same shape."""
        self.transmitter.load_state_dict(state["transmitter"])
        self.receiver.load_state_dict(state["receiver"])
        self.method = state.get("method", self.method)
        self.train_snr_db = tuple(state.get("train_snr_db", self.train_snr_db))
        self.episodes = int(state.get("episodes", self.episodes))
        self.history = [(int(e), float(b)) for e, b in state.get("history", [])]
        self.wall_time_s = float(state.get("wall_time_s", self.wall_time_s))
        self._refresh()

    @classmethod
    def from_state_dict(cls, state: dict, device: torch.device | str = "cpu") -> TrainedCode:
        """Rebuild a code saved with :meth:`state_dict`."""
        cfg_cls, _ = _method(state["method"])
        cfg = cfg_cls(**{**state["config"], "hidden": tuple(state["config"]["hidden"])})
        K, M = (
            state["transmitter"]["net.0.weight"].shape[1],
            state["receiver"]["net.0.weight"].shape[1],
        )
        tx = Transmitter(K, M, cfg.hidden, None).to(device)
        rx = Receiver(K, M, cfg.hidden, None).to(device)
        code = cls(tx, rx, state["method"], cfg, tuple(state["train_snr_db"]))
        code.load_state_dict(state)
        return code

    def __repr__(self) -> str:
        return (
            f"TrainedCode(method={self.method!r}, train_snr_db={self.train_snr_db}, "
            f"episodes={self.episodes})"
        )


class _Metered:
    """An env proxy that sums the rewards and correct decisions of the episodes played (the
    training cross-entropy and BLER for the metrics), without changing anything else."""

    def __init__(self, env: ChannelCodingVecEnv) -> None:
        self._env = env
        self.reset_meter()

    def reset_meter(self) -> None:
        self.reward_sum = torch.zeros((), dtype=torch.float64, device=self._env.device)
        self.correct_sum = torch.zeros((), dtype=torch.float64, device=self._env.device)
        self.episodes = 0

    def __getattr__(self, name: str):
        return getattr(self._env, name)

    def step(self, receiver_output: Tensor):
        out = self._env.step(receiver_output)
        if receiver_output.dtype.is_floating_point:  # rewards are log-probabilities
            self.reward_sum += out[1].detach().sum(dtype=torch.float64)
        self.correct_sum += out[4]["correct"].sum(dtype=torch.float64)
        self.episodes += self._env.num_envs
        return out


def train_channel_code(
    method: str,
    train_snr_db: float | Sequence[float] = DEFAULT_TRAIN_SNR_DB,
    *,
    channel_factory: Callable[[float], Channel] | None = None,
    fidelity: str | Fidelity = "default",
    episodes: int | None = None,
    batch_size: int | None = None,
    config: CodingConfig | None = None,
    seed: int = 0,
    device: torch.device | str = "cpu",
    eval_snr_db: float | None = 5.0,
    eval_every: int | None = None,
    eval_blocks: int | None = None,
    eval_callback: Callable[[int, float], bool | None] | None = None,
    target_bler: float | None = None,
    B: int = 4,
    M: int = 7,
    checkpoint: Checkpointer | None = None,
    metrics: MetricsLog | None = None,
) -> TrainedCode:
    """Train one transmitter/receiver pair of ``method`` on the one-step channel-coding game.

    Args:
        method: ``"ddpg"``, ``"reinforce"``, ``"a2c"`` or ``"ae"`` (AE (KNOWN CHANNEL)).
        train_snr_db: one SNR, or several cycled step by step (one channel each).
        channel_factory: ``snr_db -> Channel``; default :class:`~effcomm.channels.AWGN`. For the
            BN figure: ``lambda s: BurstNoise.from_expected_snr(s, p_b, 2.0)``.
        fidelity: its :attr:`~effcomm.fidelity.Fidelity.coding` budget; ``episodes``,
            ``batch_size``, ``eval_every``, ``eval_blocks`` override its fields, ``config``
            replaces :func:`default_config`.
        seed: seeds the networks' initialisation, the envs (messages, channel noise) and the
            learner (exploration); the same seed gives the same code on CPU.
        device: where training runs.
        eval_snr_db: SNR of the convergence history (``channel_factory(eval_snr_db)``); None
            records no history.
        eval_callback: called as ``eval_callback(episodes, bler)`` at each history point; a
            True return stops training.
        target_bler: stop at the first history point with BLER <= target (for time-to-target).
        B, M: bits per message and channel uses.
        checkpoint: saves the whole training state (networks, optimisers, replays, generators,
            history) periodically; if it holds a state, training resumes from it and ends as an
            uninterrupted run would, bit for bit on CPU.
        metrics: logs at each history point (every ``eval_every`` episodes) ``eval_bler``,
            ``train_ce`` and ``train_bler`` (the cross-entropy and BLER of the episodes played
            since the last row), ``lr``, ``exploration_std`` (DDPG), ``train_seconds`` and
            ``budget_used`` (episodes played over ``episodes``, what `effcomm status` shows).

    Returns:
        The :class:`TrainedCode`, with its history ``[(episodes, BLER)]``.
    """
    cfg_cls, learner_cls = _method(method)
    budget = get_fidelity(fidelity).coding
    episodes = check_python_int("episodes", budget.episodes if episodes is None else episodes, 1)
    batch_size = check_python_int(
        "batch_size", budget.batch_size if batch_size is None else batch_size, 1
    )
    eval_every = check_python_int(
        "eval_every", budget.eval_every if eval_every is None else eval_every, 1
    )
    eval_blocks = check_python_int(
        "eval_blocks", budget.eval_blocks if eval_blocks is None else eval_blocks, 1
    )
    check_python_int("seed", seed, 0)
    snrs = (train_snr_db,) if isinstance(train_snr_db, int | float) else tuple(train_snr_db)
    if not snrs or any(not isinstance(s, int | float) or math.isnan(s) for s in snrs):
        raise ValueError(
            f"train_snr_db must be a number or a non-empty sequence, got {train_snr_db!r}"
        )
    if target_bler is not None and not 0 < target_bler < 1:
        raise ValueError(f"target_bler must be in (0, 1), got {target_bler!r}")
    if config is None:
        config = default_config(method, fidelity)
    elif not isinstance(config, cfg_cls):
        raise ValueError(f"config must be a {cfg_cls.__name__} for method {method!r}")
    factory = channel_factory if channel_factory is not None else AWGN
    device = torch.device(device)

    envs = [
        _Metered(
            ChannelCodingVecEnv(
                batch_size, B, M, factory(s), device=device, seed=sub_seed(seed, "env", i)
            )
        )
        for i, s in enumerate(snrs)
    ]
    for env in envs:
        env.reset()
    gen = torch.Generator(device=device).manual_seed(sub_seed(seed, "learner", bits=32))
    with torch.random.fork_rng(devices=[]):  # network init without touching the global RNG
        torch.manual_seed(sub_seed(seed, "init", bits=32))
        learner = learner_cls(config, 2**B, M, device, gen)

    eval_channel = factory(eval_snr_db) if eval_snr_db is not None else None
    history: list[tuple[int, float]] = []

    def evaluate(done: int) -> bool:
        if eval_channel is None:
            return False
        code = TrainedCode(learner.transmitter, learner.receiver, method, config, snrs, done)
        eval_gen = torch.Generator(device=device).manual_seed(sub_seed(seed, "eval", bits=32))
        est = simulate_bler(
            code.modulate,
            code.decode,
            eval_channel,
            2**B,
            eval_blocks + 1,
            eval_blocks,
            batch_size=eval_blocks,
            generator=eval_gen,
            device=device,
        )
        learner.transmitter.train().requires_grad_(True)
        learner.receiver.train().requires_grad_(True)
        history.append((done, est.value))
        stop = eval_callback(done, est.value) if eval_callback is not None else None
        return bool(stop) or (target_bler is not None and est.value <= target_bler)

    def log(done: int) -> None:
        if metrics is None:
            return
        played = sum(e.episodes for e in envs)
        row: dict[str, float] = {}
        if history and history[-1][0] == done:
            row["eval_bler"] = history[-1][1]
        if played:
            row["train_ce"] = -float(sum(e.reward_sum for e in envs)) / played
            row["train_bler"] = 1.0 - float(sum(e.correct_sum for e in envs)) / played
        row["lr"] = learner.optimizers()[0].param_groups[0]["lr"]
        if isinstance(learner, DDPGLearner):
            row["exploration_std"] = learner.exploration_scale(done) * config.exploration_std
        row["train_seconds"] = train_time
        row["budget_used"] = min(done / episodes, 1.0)  # read by `effcomm status`
        metrics.log(done, **row)
        for e in envs:
            e.reset_meter()

    def train_state() -> dict:
        return {
            "loop": {"done": done, "train_time": train_time, "next_eval": next_eval, "step": step},
            "history": [list(h) for h in history],
            "learner": capture_state(learner),
            "envs": [capture_state(e._env) for e in envs],
            "meters": [capture_state(e, 1) for e in envs],
            "metrics": metrics.state() if metrics is not None else [],
        }

    done = 0
    train_time = 0.0
    next_eval = 0
    step = 0
    resumed = checkpoint.load() if checkpoint is not None else None
    if resumed is not None:
        loop = resumed["loop"]
        done, train_time = int(loop["done"]), float(loop["train_time"])
        next_eval, step = int(loop["next_eval"]), int(loop["step"])
        history[:] = [(int(e), float(b)) for e, b in resumed["history"]]
        restore_state(learner, resumed["learner"])
        for e, st, meter in zip(envs, resumed["envs"], resumed["meters"], strict=True):
            restore_state(e._env, st)
            restore_state(e, meter)
        if metrics is not None:
            metrics.load_state(resumed["metrics"])
    while done < episodes:
        if done >= next_eval:
            stop = evaluate(done)
            log(done)
            if stop:
                break
            next_eval += eval_every
        t0 = time.perf_counter()
        learner.set_progress(done / episodes)
        done += learner.step(envs[step % len(envs)], done)
        train_time += time.perf_counter() - t0
        step += 1
        if checkpoint is not None:
            checkpoint.maybe_save(step, train_state)
    else:
        evaluate(done)
        log(done)
    return TrainedCode(
        learner.transmitter, learner.receiver, method, config, snrs, done, history, train_time
    )

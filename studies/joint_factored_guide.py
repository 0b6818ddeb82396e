"""Both agents learning with a factored guide: a latent intent per state, and a learned codebook
from intents to words.

The learned teams of `BINARY (CTDE, FAST SCOUT, ALTERNATING)` lose to HAMMING (HC) at p_e
0.05-0.15 in the code itself: exact alternation from them ends 3.6-5.3% above it at p_e = 0.1
(studies/README.md, "From a learned team to a better one"). Their guide picks one of 128 words
in each of the 4,096 states, so each state's word is learned from that state's episodes alone,
and states that want the same move need not share a word. Separation's guide (HAMMING (HC))
has the other structure: an intended move per state, then a fixed codeword per move. This
guide learns both parts from the team reward, from random networks, with no code fitted in:

- an intent DQN over ``--latent`` symbols (16 by default, as the scout's moves) per state,
  bootstrapping from its own next state's value, as the paper's guide does over words;
- a codebook DQN whose observation is the one-hot intent and whose actions are the 2^M words,
  regressed on the team's centralised target ``r + gamma max_z Q_intent(s', z)`` (the CTDE
  target the scout has): every state that chose an intent trains that intent's word, so the
  code is learned from all of them at once;
- both epsilon-greedy on the guide's schedule; the word sent is the codebook's (exploring)
  choice for the intent's (exploring) choice.

The scout is `BINARY (CTDE)`'s, with ``--scout-updates`` steps per guide step (4, the fast
scout of the alternating column). It changes what the guide is (a bottleneck of ``--latent``
words at most), so under the fidelity rule it could only be an opt-in column; this is a
study, to compare with the fast-scout CTDE screen of the same size (2 members, seed 0: 3.077 /
4.798 steps at p_e = 0.1 / 0.2). Greedy evaluation on 5,000 episodes, as the other screens.

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_factored_guide.py --fidelity default
"""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import torch
from studies.scout_mi import bsc_ensemble, ensemble_parser
from torch import Tensor, nn

from effcomm.agents.dqn import DQN
from effcomm.agents.nets import EnsembleMLP
from effcomm.agents.replay import ReplayBuffer
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.evaluation import episode_lengths
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training
from effcomm.train.guided_robot.observations import pair_ids, pair_ids_of_obs, scout_view
from effcomm.train.guided_robot.trained import TrainedJoint


class FactoredGuide(nn.Module):
    """Greedy intent then greedy word: ``[K, N, 2L^2] -> [K, N, 2^M]``, the one-hot of the
    word (what :class:`TrainedJoint` takes the argmax of)."""

    def __init__(self, intent: EnsembleMLP, codebook: EnsembleMLP) -> None:
        super().__init__()
        self.intent, self.codebook = intent, codebook
        self.num_models = intent.num_models

    def words(self, obs: Tensor) -> Tensor:
        """``[K, N]`` word indices."""
        z = self.intent(obs).argmax(-1)  # [K, N]
        eye = torch.eye(self.intent.out_dim)
        return self.codebook(eye[z]).argmax(-1)

    def forward(self, obs: Tensor) -> Tensor:
        return nn.functional.one_hot(self.words(obs), self.codebook.out_dim).float()

    def member(self, k: int) -> FactoredGuide:
        return FactoredGuide(self.intent.member(k), self.codebook.member(k))


class FactoredGuideLearners(JointLearners):
    """JointLearners (binary guide, CTDE scout) whose guide is an intent DQN and a codebook DQN
    (module docstring)."""

    def __init__(self, c, gen, latent: int) -> None:
        super().__init__(c, gen)
        if not (self.binary and self.central):
            raise ValueError("the factored guide needs the binary guide and the CTDE scout")
        K, L, M = c.num_models, c.L, c.M
        self.intent = DQN(2 * L * L, latent, c.guide_dqn, K, gen)
        self.codebook = DQN(latent, 2**M, c.guide_dqn, K, gen)
        self.guide = self.intent  # the scout's centralised target: r + gamma V_intent(s')
        self.eye = torch.eye(latent)
        self.gbuf = ReplayBuffer(
            c.guide_dqn.replay_capacity,
            {"q": ((), torch.long), "action": ((), torch.long), "word": ((), torch.long),
             "reward": ((), torch.float32), "next_q": ((), torch.long),
             "done": ((), torch.bool)},
            K,
        )  # fmt: skip

    def optimizers(self) -> list[tuple[torch.optim.Optimizer, float]]:
        lr = self.c.guide_dqn.lr
        return [(self.intent.optimizer, lr), (self.codebook.optimizer, lr),
                (self.scout.optimizer, self.c.scout.lr)]  # fmt: skip

    def step(self, eps: Tensor, episodes: Tensor) -> Tensor:
        c = self.c
        q = torch.stack([pair_ids(e) for e in self.envs])  # [K, N]
        z = self.intent.act(self.obs_table[q], eps, self.gen)  # [K, N]
        w = self.codebook.act(self.eye[z], eps, self.gen)  # [K, N]
        y = torch.stack([e.transmit(self.symbols[w[k]]) for k, e in enumerate(self.envs)])
        y = scout_view(self.views, y, c.scout_input)
        a2 = self.scout.act(y, eps, self.gen)
        out = [e.step(a2[k]) for k, e in enumerate(self.envs)]
        reward = torch.stack([o[1] for o in out])
        term = torch.stack([o[2] for o in out])
        next_q = torch.stack([pair_ids_of_obs(o[4]["final_observation"], c.L) for o in out])
        self.gbuf.add(q=q, action=z, word=w, reward=reward, next_q=next_q, done=term)
        self.sbuf.add(obs=y, action=a2, reward=reward, next_q=next_q, done=term)
        return torch.stack([o[4]["episode_length"] for o in out])  # [K, N]

    def update(self, episodes: Tensor, active: Tensor | None = None) -> None:
        c, table = self.c, self.obs_table
        b = self.gbuf.sample(self.guide_batch, self.gen)
        next_obs = table[b["next_q"]]
        self.intent.update(table[b["q"]], b["action"], b["reward"], next_obs, b["done"],
                           active=active)  # fmt: skip
        y_t = self.intent.td_target(b["reward"], next_obs, b["done"])
        self.codebook.update(self.eye[b["action"]], b["word"], b["reward"], None, b["done"],
                             active, target=y_t)  # fmt: skip
        for _ in range(c.scout_updates):
            s = self.sbuf.sample(c.scout.batch_size, self.gen)
            self.update_scout(s, active)

    def snapshot(self, history, seconds, env_steps, updates) -> TrainedJoint:
        guide = FactoredGuide(copy.deepcopy(self.intent.q), copy.deepcopy(self.codebook.q))
        return TrainedJoint(self.c, guide, copy.deepcopy(self.scout.q), history, seconds,
                            env_steps, updates)  # fmt: skip


def cells(tj: TrainedJoint, points: list[float]) -> list[str]:
    """Per member: greedy mean steps on 5,000 episodes ± the 95% half-width, episodes at
    t_max, the words the guide sends over all states and the scout's moves over the 2^M words."""
    M, L = tj.config.M, tj.config.L
    words = message_index_to_symbols(torch.arange(2**M), M).float()
    out = []
    for k, p in enumerate(points):
        member = tj[k]
        st = episode_lengths(member.make_env(5000, seed=123), member.act)
        with torch.no_grad():
            moves = len(np.unique(member.scout(words[None])[0].argmax(-1).numpy()))
            sent = member.guide.words(member._obs_table[None])[0]
        out.append(f"p_e={p:g}: {st.mean.value:.3f} +- {st.mean.ci95:.3f} ({st.truncated} trunc, "
                   f"{len(sent.unique())} words over {L**4} states, {moves} moves)")  # fmt: skip
    return out


def main() -> None:
    ap = ensemble_parser(__doc__.splitlines()[0])
    ap.set_defaults(scout_recipe="ctde")
    ap.add_argument("--latent", type=int, default=16, help="intents per state (>= 2)")
    ap.add_argument("--scout-updates", type=int, default=4, help="scout steps per guide step")
    args = ap.parse_args()
    if args.latent < 2 or args.scout_updates < 1:
        raise SystemExit("need --latent >= 2 and --scout-updates >= 1")
    if args.scout_recipe != "ctde":
        raise SystemExit("the factored guide trains the CTDE scout: --scout-recipe ctde")
    if args.save is not None:
        raise SystemExit("--save: a factored guide is not a run folder's guide network")
    points, cfg, gen = bsc_ensemble(args)
    cfg = replace(cfg, scout_updates=args.scout_updates)
    learners = FactoredGuideLearners(cfg, gen, args.latent)
    tj = run_training(cfg, learners, gen)
    print(f"factored guide, {args.latent} intents, scout-updates {args.scout_updates}, "
          f"{args.fidelity} seed {args.seed} {tj.wall_seconds:.0f}s {tj.updates} updates | "
          + " | ".join(cells(tj, points)))  # fmt: skip


if __name__ == "__main__":
    main()

"""Learning agents: the paper's networks and the algorithms built on them.

One home per part: networks and target updates in :mod:`effcomm.agents.nets`, Adam with
per-member steps (an ensemble member can be frozen) in :mod:`effcomm.agents.optim`, the replay
buffer in :mod:`effcomm.agents.replay`, exploration noise in :mod:`effcomm.agents.noise`, the
epsilon schedule in :mod:`effcomm.agents.exploration`.

Three learner interfaces serve three training loops; they differ in who owns the env:

- the algorithms, :class:`~effcomm.agents.dqn.DQN` and :class:`~effcomm.agents.ddpg.DDPG`:
  ``update(obs, action or message, reward, next_obs, done, ...) -> losses``, one gradient step
  on a minibatch ``[K, B, ...]`` of ``K`` models. The caller owns envs, replay and exploration:
  the guided-robot trainer (:mod:`effcomm.train.guided_robot`) steps ``K`` ensemble members as
  one batch.
- :class:`effcomm.comm.learner.Learner`: ``act``, ``env_action``, ``store``, ``update``; one
  agent of a PettingZoo game, whose trainer steps the envs.
  :class:`~effcomm.comm.learner.IndependentLearner` is built on the algorithms above (``K = 1``,
  a replay per head).
- :class:`effcomm.agents.coding.CodingLearner`: ``step(env, episodes_done) -> episodes played``;
  each channel-coding method plays and learns a whole step itself, because its play is part of
  its update: the AE backpropagates through ``env.transmit`` (no stored transition can stand in
  for that), and REINFORCE and A2C alternate receiver and transmitter phases, each on a fresh
  batch of episodes, within one step.
"""

from effcomm.agents.nets import PAPER_HIDDEN, PAPER_INIT_STD, mlp

__all__ = ["PAPER_HIDDEN", "PAPER_INIT_STD", "mlp"]

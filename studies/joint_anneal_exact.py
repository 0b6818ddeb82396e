"""Does annealing select a good joint code? Logit (quantal-response) dynamics on the exact model.

`studies/joint_gap.py` found the paper's trained teams near a poor equilibrium, and
`studies/joint_room.py` that even exact joint descent from a random decoder ends above OPT (HC)
at p_e <= 0.2 (2.916 / 4.470 at p_e = 0.1 / 0.2 against 2.828 / 4.390). Entropy-regularised
learners (soft Q-learning, a softmax policy at a temperature lowered over training) follow, in
the limit of exact learning, the logit dynamics of the game: each agent plays a softmax of its
exact values at temperature T. At high T there is one (near-uniform) fixed point; lowering T
slowly traces it down to one equilibrium, the classic route of equilibrium selection
(Harsanyi-Selten's tracing, McKelvey-Palfrey's logit equilibria). This script asks, with no
sampling noise and no function approximation, whether that route ends at a good code from a
random start, which would make an annealed-entropy recipe worth building, or not, which rules it
out cheaply.

On the exact BSC model of :mod:`effcomm.baselines.joint_opt` (8x8 grid, delta = 0): a
stochastic guide ``pi_g[treasure, scout, word]`` and decoder ``pi_s[received word, move]``;
per step at temperature T, both are moved (step ``--damping``) towards the softmax of their
exact costs: the guide's expected steps of each word, the scout's expected steps of each move
given the received word (the first-order score of joint_opt, normalised by the word's
probability). T falls geometrically from ``--t0`` to ``--t1`` over ``--steps`` steps. The end:
the decoder's argmax, the guide's exact best response to it, then ``joint_descent`` (the same
local search as JOINT OPT) polishes it with ``--polish``; both are printed beside OPT (HC).

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_anneal_exact.py --p-e 0.1,0.2 --seeds 0,1

Which part of a recipe selects the code (2026-12-18): ``--rule epsilon`` moves each agent
towards its epsilon-greedy response instead (epsilon from ``--t0`` to ``--t1``, the exact limit
of the DQN recipes), ``--scale-guide`` / ``--scale-scout`` scale one agent's temperature (0: it
best-responds while the other anneals) and ``--damping-scout`` gives the scout its own step
(studies/README.md, "What selects the code").
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from effcomm.baselines.joint_opt import (
    _Model,
    evaluate_joint,
    hamming_decoder,
    joint_descent,
    opt_hc_words,
)


def softmax(x: np.ndarray, axis: int = -1) -> np.ndarray:
    z = x - x.max(axis=axis, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=axis, keepdims=True)


def _response(cost: np.ndarray, level: float, rule: str) -> np.ndarray:
    """The policy an agent moves towards, over the last axis of its exact ``cost``: the softmax
    of ``-cost / level`` ("logit"; level 0: the best response), or the best response mixed with
    the uniform policy at weight ``level`` ("epsilon", what an epsilon-greedy learner plays)."""
    if rule == "logit" and level > 0.0:
        return softmax(-cost / level)
    best = np.zeros_like(cost)
    np.put_along_axis(best, cost.argmin(-1)[..., None], 1.0, axis=-1)
    if rule == "logit":
        return best
    return (1.0 - level) * best + level / cost.shape[-1]


def anneal(
    p_e: float,
    seed: int,
    t0: float,
    t1: float,
    steps: int,
    damping: float,
    rule: str = "logit",
    scale: tuple[float, float] = (1.0, 1.0),
    damping_scout: float | None = None,
    init_std: float = 1.0,
) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float, int]]]:
    """The logit dynamics from a random start; returns the decoder ``[W, 16]`` and guide
    ``[C, C, W]`` probabilities and ``(T, exact expected steps of the stochastic pair, moves in
    the argmax decoder)`` every tenth of the run. ``rule="epsilon"``: each agent moves towards
    its epsilon-greedy response instead, epsilon falling from ``t0`` to ``t1``. ``scale``:
    (guide, scout) multipliers of the level (0: that agent plays its best response);
    ``damping_scout``: the scout's own step (None: ``damping``); ``init_std``: the start's
    logits ~ N(0, init_std^2) (0: both policies exactly uniform)."""
    damping_s = damping if damping_scout is None else damping_scout
    m = _Model(p_e, 0.0, 8, 7)
    rng = np.random.default_rng(seed)
    C, W = m.C, m.W
    pi_s = softmax(rng.normal(0.0, 1.0, (W, 16)) * init_std)  # [W, 16]
    pi_g = softmax(rng.normal(0.0, 1.0, (C, C, W)) * init_std)  # [C, C, W]
    trace = []
    for i, T in enumerate(np.geomspace(t0, t1, steps)):
        conf = m.channel @ pi_s  # [W, 16]: P(move | word sent)
        probs = pi_g @ conf  # [C, C, 16]
        P = np.einsum("gsm,smt->gst", probs, m.T)
        A = m._system(P)
        V = np.linalg.solve(A, m.cost[..., None])[..., 0]  # [C, C]
        d = np.linalg.solve(A.transpose(0, 2, 1), m.start[..., None])[..., 0]  # occupancy
        Q = 1.0 + m.move_values(V)  # [C, C, 16]
        q_guide = Q @ conf.T  # [C, C, W]
        weight = d[..., None] * (pi_g @ m.channel)  # [C, C, W]: visits receiving y
        score = weight.reshape(-1, W).T @ Q.reshape(-1, 16)  # [W, 16]
        score /= np.maximum(weight.sum((0, 1)), 1e-300)[:, None]
        pi_g = (1 - damping) * pi_g + damping * _response(q_guide, T * scale[0], rule)
        pi_s = (1 - damping_s) * pi_s + damping_s * _response(score, T * scale[1], rule)
        if i % max(steps // 10, 1) == 0 or i == steps - 1:
            moves = len(np.unique(pi_s.argmax(-1)))
            trace.append((float(T), m.mean(V), moves))
    return pi_s, pi_g, trace


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--p-e", default="0.1,0.2", help="comma-separated crossover probabilities")
    ap.add_argument("--seeds", default="0,1", help="comma-separated random starts")
    ap.add_argument("--t0", type=float, default=3.0, help="first temperature (steps)")
    ap.add_argument("--t1", type=float, default=0.003, help="last temperature (steps)")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--damping", type=float, default=0.3)
    ap.add_argument("--polish", action="store_true", help="then joint_descent (minutes each)")
    ap.add_argument("--rule", default="logit", choices=("logit", "epsilon"),
                    help="epsilon: epsilon-greedy responses, from --t0 to --t1")  # fmt: skip
    ap.add_argument("--scale-guide", type=float, default=1.0,
                    help="the guide's temperature (epsilon) over T; 0: best response")  # fmt: skip
    ap.add_argument("--scale-scout", type=float, default=1.0, help="the scout's, likewise")
    ap.add_argument("--damping-scout", type=float, default=None,
                    help="the scout's step (default: --damping)")  # fmt: skip
    ap.add_argument("--init-std", type=float, default=1.0,
                    help="the start's logits' std (0: uniform policies; default 1)")  # fmt: skip
    args = ap.parse_args()
    if args.init_std < 0:
        raise SystemExit(f"--init-std must be >= 0, got {args.init_std}")
    if not (args.t0 > args.t1 > 0 and args.steps >= 2 and 0 < args.damping <= 1):
        raise SystemExit("need --t0 > --t1 > 0, --steps >= 2 and --damping in (0, 1]")
    if args.rule == "epsilon" and args.t0 > 1:
        raise SystemExit(f"--rule epsilon needs --t0 <= 1 (an epsilon), got {args.t0}")
    if args.scale_guide < 0 or args.scale_scout < 0:
        raise SystemExit("--scale-guide and --scale-scout must be >= 0")
    if args.damping_scout is not None and not 0 < args.damping_scout <= 1:
        raise SystemExit(f"--damping-scout must be in (0, 1], got {args.damping_scout}")
    for p_e in (float(x) for x in args.p_e.split(",")):
        m = _Model(p_e, 0.0, 8, 7)
        opt_hc = m.mean(evaluate_joint(opt_hc_words(p_e), hamming_decoder(), p_e))
        for seed in (int(s) for s in args.seeds.split(",")):
            t = time.process_time()
            pi_s, pi_g, trace = anneal(p_e, seed, args.t0, args.t1, args.steps, args.damping,
                                       args.rule, (args.scale_guide, args.scale_scout),
                                       args.damping_scout, args.init_std)  # fmt: skip
            decoder = pi_s.argmax(-1)
            # policy iteration from the annealed guide's argmax (value iteration, the fallback
            # for an improper start, converges slowly at p_e = 0.3)
            try:
                _, V = m.guide_response(decoder, pi_g.argmax(-1))
                response = f"{m.mean(V):.3f}"
            except RuntimeError as e:  # p_e = 0.3: value iteration's 100K sweeps run out
                response = f"not computed ({e})"
            polish = ""
            if args.polish:
                sol = joint_descent(decoder, p_e)
                polish = f", polished {sol.mean_steps:.3f} ({len(np.unique(sol.decoder))} moves)"
            print(f"p_e {p_e:g} seed {seed}: annealed argmax + guide response {response} "
                  f"({len(np.unique(decoder))} moves){polish}; OPT (HC) {opt_hc:.3f}; "
                  f"{time.process_time() - t:.0f} CPU s", flush=True)  # fmt: skip
            print("   T / stochastic pair's steps / moves: " + ", ".join(
                f"{T:.3g}/{J:.3f}/{k}" for T, J, k in trace))  # fmt: skip


if __name__ == "__main__":
    main()

"""Guided-robot trainers: they learn small grids, are reproducible, and round-trip checkpoints."""

import csv
import json
import math
from dataclasses import replace

import pytest
import torch
from torch import Tensor

from effcomm.agents.ddpg import DDPGConfig
from effcomm.agents.dqn import DQNConfig
from effcomm.agents.exploration import EpsilonSchedule
from effcomm.baselines import lower_bound
from effcomm.channels import ChannelSpec
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths
from effcomm.train.guided_robot import (
    JointConfig,
    NoiselessConfig,
    TrainedJoint,
    config_from_dict,
    config_to_dict,
    default_joint_config,
    default_noiseless_config,
    evaluate_run,
    load_trained,
    save_joint,
    save_separation,
    train_joint,
    train_noiseless_dqn,
)
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training
from effcomm.train.guided_robot.noiseless import NoiselessLearners

torch.set_num_threads(1)

L = 4


def _small_noiseless(**kw):
    base = {
        "L": L, "t_max": 50, "episodes": 60_000, "num_envs": 32, "updates_per_step": 2.0,
        "learning_starts": 256, "epsilon": EpsilonSchedule(decay_episodes=3_000),
        "lr_final_ratio": 1.0,
    }  # fmt: skip
    base.update(kw)
    return default_noiseless_config("quick", deltas=(0.0,), **base)


#: Adam steps fitting the fixed Hamming scout before training, where the test is about something
#: else (seeding, resuming, budgets, REAL messages, checkpoints): the fit path still runs and
#: draws from the run's generator, at a tenth of the 1000 steps (seconds per run) of ``quick``.
FEW_FIT_STEPS = 100


def _small_joint(**kw):
    base = {
        "L": L, "t_max": 50, "episodes": 60_000, "num_envs": 32, "updates_per_step": 2.0,
        "learning_starts": 256, "scout_delay_episodes": 5_000,
        "epsilon": EpsilonSchedule(decay_episodes=3_000),
        "channels": (ChannelSpec("bsc", p_e=0.0),),
    }  # fmt: skip
    base.update(kw)
    return default_joint_config("quick", **base)


def _table_mean(table: torch.Tensor, seed: int = 7) -> float:
    env = GuidedRobotVecEnv(4000, L, 0.0, t_max=50, seed=seed)
    return episode_lengths(env, lambda e: table[e.treasure_cell, e.scout_cell]).mean.value


@pytest.fixture(scope="module")
def noiseless():
    return train_noiseless_dqn(_small_noiseless())  # 38 s on one idle core (2026-12-18)


@pytest.fixture(scope="module")
def joint():
    # L = 3 keeps this at 53 s on one idle core (both agents learning, 2026-12-18); see
    # test_joint_binary_noiseless_channel_near_lb.
    return train_joint(_small_joint(L=3, episodes=30_000, scout_delay_episodes=3_000))


@pytest.mark.slow
def test_noiseless_dqn_near_lb(noiseless):
    # L = 4, delta = 0: LB = 1.45; within 5% on 4000 episodes (CI about 0.02). Constant lr:
    # with the cosine decay of `quick` this small budget ends at about 1.77.
    lb = lower_bound(L, 0.0)
    assert noiseless.tables.shape == (1, L * L, L * L)
    assert _table_mean(noiseless.table(0)) <= 1.05 * lb


@pytest.mark.slow
def test_joint_binary_noiseless_channel_near_lb(joint):
    # L = 3, BSC(0): LB = 1.222; a scout that ignores the guide needs about 10x that. Both
    # agents learning, the scout from a random orthogonal network, reach 1.575 after 6.2K
    # updates (2026-12-17, 4000 episodes; 1.618 from PyTorch's default init, 5.27 with 12K
    # episodes instead of 30K): the guide is limited to the moves of the scout's initial code
    # (studies/README.md). The bound below is that measurement plus margin, not "near LB".
    lb = lower_bound(3, 0.0)
    m = joint[0]
    stats = episode_lengths(m.make_env(4000, seed=3), m.act)
    assert stats.truncated == 0
    assert stats.mean.value <= 1.6 * lb
    assert len(joint.history.episodes) > 0


def test_same_seed_same_result():
    # 150 vector steps of 32 envs: 286 updates after learning_starts (the 2K episodes this took
    # before made about 1.2K): enough for any nondeterminism to show in the weights.
    cfg = _small_noiseless(episodes=10**9, env_steps=32 * 150)
    a, b = train_noiseless_dqn(cfg), train_noiseless_dqn(cfg)
    assert a.updates > 250
    assert torch.equal(a.tables, b.tables)
    assert all(torch.equal(x, y) for x, y in zip(a.q.parameters(), b.q.parameters(), strict=True))
    cj = _small_joint(episodes=10**9, env_steps=32 * 150, scout_delay_episodes=0,
                      scout_init_steps=FEW_FIT_STEPS)  # fmt: skip
    ja, jb = train_joint(cj), train_joint(cj)
    assert ja.updates > 250
    assert all(
        torch.equal(x, y) for x, y in zip(ja.guide.parameters(), jb.guide.parameters(), strict=True)
    )
    assert all(
        torch.equal(x, y) for x, y in zip(ja.scout.parameters(), jb.scout.parameters(), strict=True)
    )


def _real_messages(**overrides) -> tuple[Tensor, TrainedJoint, GuidedRobotVecEnv]:
    """Train a small REAL team over AWGN 10 dB; its greedy messages ``[16, 7]`` on a fresh env,
    after checking their power normalisation."""
    cfg = _small_joint(
        guide="real", channels=(ChannelSpec("awgn", snr_db=10.0),), scout_delay_episodes=0,
        scout_init_steps=FEW_FIT_STEPS, **overrides,
    )  # fmt: skip
    trained = train_joint(cfg)
    assert trained.updates > 100  # the guide did train (150 episodes: 238 updates)
    tr = trained[0]
    env = tr.make_env(16, seed=0)
    env.reset()
    m = tr.message(env)
    assert torch.allclose(m.pow(2).sum(-1), torch.full((16,), 7.0), atol=1e-4)
    return m, tr, env


def test_real_guide_trains_and_normalises():
    _real_messages(episodes=200)


@pytest.mark.parametrize(
    "ddpg",
    [
        DDPGConfig(candidates=4, action_layer=1),
        DDPGConfig(candidates=4, max_target=True, critic_hidden=(32, 16)),
    ],
)
def test_real_guide_with_candidate_words_trains(ddpg):
    m, tr, env = _real_messages(episodes=150, guide_ddpg=ddpg)
    again = train_joint(tr.config)  # the candidate words come from the run's generator
    assert torch.equal(again[0].message(env), m)


def test_config_round_trip():
    cfg = _small_joint(channels=(ChannelSpec("awgn", snr_db=math.inf), ChannelSpec("bn", 0, 3.0)))
    d = json.loads(json.dumps(config_to_dict(cfg)))
    assert config_from_dict(d) == cfg
    n = _small_noiseless()
    assert config_from_dict(json.loads(json.dumps(config_to_dict(n)))) == n


def test_save_load_round_trip(tmp_path):
    # Briefly trained agents (not the module's fixtures: a `-m "not slow"` run keeps this test
    # without their minute of training); what is saved need not be good, only restored exactly.
    few = dict(episodes=10**9, env_steps=32 * 50)
    m = train_joint(_small_joint(L=3, scout_init_steps=FEW_FIT_STEPS, **few))[0]
    noiseless = train_noiseless_dqn(_small_noiseless(**few))
    assert m.config.L == 3
    run = save_joint(tmp_path / "joint", m, {"mean_steps": 1.0})
    assert (run / "result.json").is_file()
    state = torch.load(run / "checkpoint.pt", weights_only=True)
    assert set(state) == {"guide", "scout"}
    loaded = load_trained(run)
    for a, b in zip(loaded.agent.guide.parameters(), m.guide.parameters(), strict=True):
        assert torch.equal(a, b)
    direct = episode_lengths(m.make_env(500, seed=11), m.act)
    again = evaluate_run(run, episodes=500, seed=11)
    assert (direct.lengths == again.lengths).all()
    sep = save_separation(
        tmp_path / "sep", noiseless.table(0), "HC", ChannelSpec("bsc", p_e=0.1), 0.0, {}, L=L,
        t_max=50,
    )  # fmt: skip
    assert torch.equal(load_trained(sep).agent.policy, noiseless.table(0))
    assert evaluate_run(sep, episodes=200, seed=0).lengths.shape == (200,)


def test_bad_parameters_raise_value_error_naming_them():
    for kw, name in [
        ({"guide": "analog"}, "guide"),
        ({"num_envs": 0}, "num_envs"),
        ({"episodes": 0}, "episodes"),
        ({"L": 1}, "L"),
        ({"deltas": (0.0, 0.1, 0.2)}, "deltas"),
        ({"scout_delay_episodes": -1}, "scout_delay_episodes"),
        ({"lr_final_ratio": 0.0}, "lr_final_ratio"),
        ({"updates_per_episode": 0.0, "updates_per_step": 0.0}, "updates_per"),
        ({"env_steps": 0}, "env_steps"),
        ({"scout_init_code": "golay"}, "scout_init_code"),
        ({"scout_init_code": "hamming", "M": 5}, "scout_init_code"),
    ]:
        with pytest.raises(ValueError, match=name):
            JointConfig(**kw)
    with pytest.raises(ValueError, match="guide='real'"):
        JointConfig(guide="real", channels=(ChannelSpec("bsc", p_e=0.1),))
    with pytest.raises(ValueError, match="kind"):
        ChannelSpec("rayleigh")
    with pytest.raises(ValueError, match="p_e"):
        ChannelSpec("bsc", p_e=0.7)
    with pytest.raises(ValueError, match="fidelity"):
        default_joint_config("fast", (ChannelSpec(),))
    with pytest.raises(ValueError, match="deltas"):
        NoiselessConfig(deltas=(2.0,))


def test_env_step_budget_stops_every_member_at_the_same_count():
    # p_e = 0.5: the scout cannot learn anything, episodes stay long; the budget still binds.
    cfg = _small_joint(
        channels=(ChannelSpec("bsc", p_e=0.0), ChannelSpec("bsc", p_e=0.5)),
        episodes=10**9, env_steps=32 * 300, scout_init_steps=FEW_FIT_STEPS,
    )  # fmt: skip
    tj = train_joint(cfg)
    assert tj.env_steps == 32 * 300


def test_hamming_initial_code_is_syndrome_decoding_then_a_permutation():
    from effcomm.codes import Hamming74
    from effcomm.codes.initial_codes import initial_code as _initial_code
    from effcomm.envs.guided_robot import message_index_to_symbols

    words = message_index_to_symbols(torch.arange(128), 7)
    gen = torch.Generator().manual_seed(0)
    code = _initial_code("hamming", words, K=3, A=16, gen=gen)  # [3, 128]
    message = Hamming74().decode_hard_symbols(words)
    for k in range(3):
        # each message's 8 words share one move, and the 16 messages use the 16 moves
        moves = [set(code[k][message == m].tolist()) for m in range(16)]
        assert all(len(v) == 1 for v in moves)
        assert sorted(v.pop() for v in moves) == list(range(16))
    balanced = _initial_code(True, words, K=1, A=16, gen=gen)
    assert torch.equal(torch.bincount(balanced[0], minlength=16), torch.full((16,), 8))


def test_scout_fitted_to_the_hamming_code_decodes_it():
    cfg = _small_joint(scout_init_code="hamming", scout_init_steps=1000, episodes=10**9,
                       env_steps=32, L=4)  # fmt: skip
    tj = train_joint(cfg)[0]
    from effcomm.codes import Hamming74
    from effcomm.envs.guided_robot import message_index_to_symbols

    words = message_index_to_symbols(torch.arange(128), 7)
    moves = tj.decode(words)
    message = Hamming74().decode_hard_symbols(words)
    agree = sum(len(set(moves[message == m].tolist())) == 1 for m in range(16))
    assert agree == 16


def test_frozen_hc_scout_keeps_the_hc_hamming_decoder_while_the_guide_learns():
    from effcomm.codes import Hamming74, hc_mapping
    from effcomm.envs.guided_robot import message_index_to_symbols

    cfg = _small_joint(scout_init_code="hamming-hc", scout_init_steps=1000, train_scout=False,
                       scout_delay_episodes=0, episodes=10**9, env_steps=32 * 300, L=4,
                       channels=(ChannelSpec("bsc", p_e=0.1),))  # fmt: skip
    tj = train_joint(cfg)
    words = message_index_to_symbols(torch.arange(128), 7)
    expected = hc_mapping().message_to_move[Hamming74().decode_hard_symbols(words)]
    assert torch.equal(tj[0].decode(words), expected)
    assert tj.updates > 0  # the guide did train
    fresh = train_joint(replace(cfg, env_steps=32))
    for a, b in zip(fresh.scout.parameters(), tj.scout.parameters(), strict=True):
        assert torch.equal(a, b)  # the scout's weights never moved


def _interrupted_then_resumed(train, cfg, folder):
    """``train(cfg)`` uninterrupted, and the same training stopped halfway (after some
    checkpoints) then resumed from its checkpoint: ``(whole, resumed)``."""
    from effcomm.runs import Checkpointer, MetricsLog

    whole = train(cfg)
    ck = Checkpointer(folder / "train_state.pt", every_s=None, every_steps=25, tag="t")
    points = len(whole.history.episodes)
    assert points >= 4
    seen = []

    def stop(ep, s, snap):
        seen.append(ep)
        if len(seen) == points // 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train(cfg, progress=stop, checkpoint=ck, metrics=MetricsLog(folder))
    assert ck.saves >= 1
    resumed = train(cfg, checkpoint=ck, metrics=MetricsLog(folder))
    assert whole.history.episodes == resumed.history.episodes
    assert (folder / "metrics.csv").read_text().count("\n") == points + 1
    with (folder / "metrics.csv").open() as f:  # what `effcomm status` reads
        used = [float(row["budget_used"]) for row in csv.DictReader(f)]
    assert used == sorted(used) and used[0] > 0 and used[-1] <= 1
    return whole, resumed


def _same_weights(a: torch.nn.Module, b: torch.nn.Module) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a.parameters(), b.parameters(), strict=True))


@pytest.mark.slow
def test_interrupted_joint_training_resumes_bit_for_bit(tmp_path):
    for guide, ch in (("binary", ChannelSpec("bsc", p_e=0.1)),
                      ("real", ChannelSpec("bn", snr_db=5.0))):  # fmt: skip
        cfg = _small_joint(guide=guide, channels=(ch,), episodes=10**9, env_steps=32 * 200,
                           scout_delay_episodes=0, history_every=10,
                           scout_init_steps=FEW_FIT_STEPS)  # fmt: skip
        whole, resumed = _interrupted_then_resumed(train_joint, cfg, tmp_path / guide)
        assert _same_weights(whole.guide, resumed.guide)
        assert _same_weights(whole.scout, resumed.scout)


def test_interrupted_noiseless_training_resumes_bit_for_bit(tmp_path):
    cfg = _small_noiseless(episodes=10**9, env_steps=32 * 200, history_every=10)
    whole, resumed = _interrupted_then_resumed(train_noiseless_dqn, cfg, tmp_path)
    assert _same_weights(whole.q, resumed.q)
    assert torch.equal(whole.tables, resumed.tables)


def test_hamming_initial_code_at_m10_decodes_the_extended_code():
    from effcomm.codes import extended_hamming_codebook, hc_mapping
    from effcomm.codes.initial_codes import initial_code as _initial_code
    from effcomm.envs.guided_robot import message_index_to_symbols

    words = message_index_to_symbols(torch.arange(1024), 10)  # [1024, 10]
    code = _initial_code(
        "extended-hamming-hc", words, K=1, A=16, gen=torch.Generator().manual_seed(0)
    )
    cb = extended_hamming_codebook(10)  # d = 4: one error corrected, all 10 channel uses count
    symbols = 1.0 - 2.0 * cb.float()
    index = {tuple(w.tolist()): i for i, w in enumerate(words)}
    moves = hc_mapping().message_to_move
    for m in range(16):
        for j in range(10):
            received = symbols[m].clone()
            received[j] = -received[j]
            assert int(code[0, index[tuple(received.tolist())]]) == int(moves[m])


def test_extended_hamming_equals_hamming_at_m7_and_is_the_default_above():
    from effcomm.codes.initial_codes import initial_code as _initial_code
    from effcomm.envs.guided_robot import message_index_to_symbols
    from effcomm.train.guided_robot import default_joint_config

    words = message_index_to_symbols(torch.arange(128), 7)
    gen = torch.Generator()
    assert torch.equal(
        _initial_code("extended-hamming-hc", words, 1, 16, gen),
        _initial_code("hamming-hc", words, 1, 16, gen),
    )
    m7 = default_joint_config("quick", M=7, scout_recipe="hamming")
    assert m7.scout_init_code == "hamming-hc"
    m10 = default_joint_config("default", M=10, scout_recipe="hamming")
    assert m10.scout_init_code == "extended-hamming-hc"


@pytest.mark.parametrize("fidelity", ["quick", "default", "paper"])
@pytest.mark.parametrize("M", [5, 7, 10])
def test_the_paper_s_scout_learns_from_a_random_network_on_the_raw_output(fidelity, M):
    """The fidelity rule: at every fidelity the default (paper) recipe trains both agents, with
    no code fitted into the scout and the raw channel output as its observation; the Hamming
    scout is opt-in, and says why where it cannot be built."""
    from effcomm.train.guided_robot import config_to_dict, default_joint_config

    bn = (ChannelSpec("bn", snr_db=5.0, p_b=0.1),)
    for channels in ((ChannelSpec("bsc", p_e=0.1),), bn):
        cfg = default_joint_config(fidelity, channels=channels, M=M)
        assert (cfg.train_scout, cfg.scout_init_code, cfg.scout_input) == (True, None, "output")
        # a random network either way: the paper's init at `paper`, orthogonal in large batches
        assert cfg.scout_init == ("network" if fidelity == "paper" else "orthogonal")
        d = config_to_dict(cfg)
        assert (d["train_scout"], d["scout_init_code"]) == (True, None)
        assert d["scout_delay_episodes"] == 0  # it learns from the first episode
    if M < 7:
        with pytest.raises(ValueError, match="scout_recipe='hamming' decodes Hamming"):
            default_joint_config(fidelity, M=M, scout_recipe="hamming")
    else:
        hs = default_joint_config(fidelity, channels=bn, M=M, scout_recipe="hamming")
        assert (hs.train_scout, hs.scout_input) == (False, "llr")
        assert hs.scout_init_code == ("hamming-hc" if M == 7 else "extended-hamming-hc")
    with pytest.raises(ValueError, match="scout_recipe must be one of learning, warm-up, hamming"):
        default_joint_config(fidelity, scout_recipe="fixed")


def test_an_older_run_s_false_scout_init_code_reads_as_none():
    from effcomm.train.guided_robot import config_from_dict, config_to_dict

    d = config_to_dict(_small_joint())
    d["scout_init_code"] = False
    assert config_from_dict(d).scout_init_code is None
    assert config_from_dict(d) == _small_joint()


def test_ml_fitted_scout_decodes_awgn_outputs_about_as_well_as_ml():
    """Fitted on AWGN outputs labelled by ML decoding, the scout's message error rate on fresh
    outputs is within 5 standard errors (of a difference of two 20K-sample rates) of ML's plus a
    1-point fitting allowance; fitted at the words only, it is worse (measured: 0.250 against
    0.228 with 1000 steps, studies/scout_decoders.py)."""
    from effcomm.channels import AWGN
    from effcomm.codes import Hamming74, hc_mapping

    code, hc = Hamming74(), hc_mapping()
    message = torch.randint(0, 16, (20_000,), generator=torch.Generator().manual_seed(0))
    y = AWGN(0.0)(code.modulate(message), generator=torch.Generator().manual_seed(1))
    ml = (code.decode_soft(y) != message).double().mean().item()
    rates = []
    for kind in ("extended-hamming-hc-ml", "hamming-hc"):
        cfg = _small_joint(scout_init_code=kind, scout_init_steps=300, train_scout=False,
                           episodes=10**9, env_steps=32,
                           channels=(ChannelSpec("awgn", snr_db=0.0),))  # fmt: skip
        move = train_joint(cfg)[0].decode(y)
        rates.append((move != hc.message_to_move[message]).double().mean().item())
    se = math.sqrt(2 * ml * (1 - ml) / 20_000)
    assert rates[0] <= ml + 0.01 + 5 * se
    assert rates[0] < rates[1]


def test_ml_fit_needs_a_channel_with_a_likelihood():
    with pytest.raises(ValueError, match="scout_init_code"):
        _small_joint(scout_init_code="extended-hamming-hc-ml",
                     channels=(ChannelSpec("bsc", p_e=0.1),))  # fmt: skip


def test_scout_input_defaults_and_configs_round_trip_through_json():
    from effcomm.train.guided_robot import config_from_dict, config_to_dict, default_joint_config

    hs = {"scout_recipe": "hamming"}
    bn = default_joint_config("default", channels=(ChannelSpec("bn", snr_db=5.0, p_b=0.1),), **hs)
    awgn = default_joint_config("default", channels=(ChannelSpec("awgn", snr_db=5.0),), **hs)
    assert (bn.scout_input, awgn.scout_input) == ("llr", "output")
    # the LLR of BPSK inputs: a REAL guide over bursty noise keeps the raw output
    assert default_joint_config("default", guide="real", channels=bn.channels,
                                **hs).scout_input == "output"  # fmt: skip
    # a noiseless low state has no finite LLR: the Hamming scout falls back to the output
    bn_inf = (ChannelSpec("bn", p_b=0.1),)
    assert default_joint_config("default", channels=bn_inf, **hs).scout_input == "output"
    assert config_to_dict(bn)["scout_input"] == "llr"
    assert config_from_dict(config_to_dict(bn)) == bn
    assert config_from_dict(config_to_dict(awgn)) == awgn
    real = default_joint_config("default", guide="real", channels=awgn.channels)
    moved = replace(real, guide_ddpg=replace(real.guide_ddpg, noise_on="message"))
    assert config_to_dict(moved)["guide_ddpg"]["noise_on"] == "message"
    assert config_from_dict(config_to_dict(moved)) == moved
    for kw in ({"candidates": 16}, {"action_layer": 1}, {"critic_hidden": (256, 256)},
               {"candidates": 16, "max_target": True}):  # fmt: skip
        moved = replace(real, guide_ddpg=replace(real.guide_ddpg, **kw))
        for name, value in kw.items():
            assert config_to_dict(moved)["guide_ddpg"][name] == value
        # through JSON, as run folders store it (tuples come back as lists)
        assert config_from_dict(json.loads(json.dumps(config_to_dict(moved)))) == moved


def test_real_recipes_set_the_real_guide_and_keep_the_paper_s_by_default():
    from effcomm.train.guided_robot import REAL_RECIPES, config_to_dict, default_joint_config

    awgn = (ChannelSpec("awgn", snr_db=5.0),)
    for fidelity in ("quick", "default", "paper"):
        paper = default_joint_config(fidelity, guide="real", channels=awgn)
        # the paper's recipe keeps DDPG's defaults: no candidate words, the paper's critic
        ddpg = config_to_dict(paper)["guide_ddpg"]
        assert (ddpg["candidates"], ddpg["max_target"], ddpg["critic_hidden"]) == (0, False, None)
        maxq = default_joint_config(fidelity, guide="real", channels=awgn, real_recipe="max-target")
        assert maxq.guide_ddpg == replace(paper.guide_ddpg, **REAL_RECIPES["max-target"])
        assert maxq.guide_ddpg != paper.guide_ddpg
        assert replace(maxq, guide_ddpg=paper.guide_ddpg) == paper  # nothing else changes
    with pytest.raises(ValueError, match="real_recipe must be one of paper-ddpg, max-target"):
        default_joint_config("default", guide="real", channels=awgn, real_recipe="wide")
    with pytest.raises(ValueError, match="real_recipe='max-target' needs guide='real'"):
        default_joint_config("default", channels=awgn, real_recipe="max-target")
    with pytest.raises(ValueError, match="real_recipe='max-target' sets guide_ddpg"):
        default_joint_config("default", guide="real", channels=awgn, real_recipe="max-target",
                             guide_ddpg=DDPGConfig())  # fmt: skip


@pytest.mark.parametrize(
    "kw",
    [
        {"scout_input": "soft"},
        {"scout_input": "llr", "channels": (ChannelSpec("bn", snr_db=math.inf, p_b=0.1),)},
    ],
)
def test_bad_scout_input_raises_naming_it(kw):
    with pytest.raises(ValueError, match="scout_input"):
        _small_joint(**kw)


def test_llr_scout_decodes_bursty_outputs_better_than_hard_decisions():
    """Over BN (p_b = 0.1, expected SNR 20 dB) the fixed Hamming scout on raw outputs is fooled
    by bursts (measured 0.067 message errors against 0.018 for hard decisions,
    studies/scout_decoders.py); on the scaled LLR it beats hard decisions. 20K messages; the
    margin is 4 standard errors of the difference of two 20K-sample rates."""
    from effcomm.channels import BurstNoise
    from effcomm.codes import Hamming74, hc_mapping

    code, hc = Hamming74(), hc_mapping()
    ch = BurstNoise.from_expected_snr(20.0, 0.1)
    spec = ChannelSpec("bn", snr_db=ch.low_snr_db, p_b=0.1)
    message = torch.randint(0, 16, (20_000,), generator=torch.Generator().manual_seed(0))
    y = ch(code.modulate(message), generator=torch.Generator().manual_seed(1))
    move = hc.message_to_move[message]
    hard = (hc.message_to_move[code.decode_hard_symbols(y)] != move).double().mean().item()
    rates = {}
    for scout_input in ("llr", "output"):
        cfg = _small_joint(scout_init_code="hamming-hc", scout_init_steps=1000,
                           train_scout=False, episodes=10**9, env_steps=32, channels=(spec,),
                           scout_input=scout_input)  # fmt: skip
        team = train_joint(cfg)[0]
        rates[scout_input] = (team.decode(y) != move).double().mean().item()
    se = math.sqrt(2 * hard * (1 - hard) / 20_000)
    assert rates["llr"] < hard - 4 * se
    assert rates["output"] > hard + 4 * se


@pytest.mark.parametrize("scout", ["learning", "hamming"])
def test_the_scout_learns_in_the_paper_s_recipe_and_not_in_the_hamming_scout_s(scout, tmp_path):
    """Both agents learn in the paper's recipe: the scout's weights move from their random
    start, and the run folder says so; the opt-in Hamming scout keeps its fitted weights."""
    from effcomm.seeding import sub_seed
    from effcomm.train.guided_robot.joint import JointLearners
    from effcomm.train.guided_robot.loop import run_training

    cfg = _small_joint(scout_recipe=scout, scout_delay_episodes=0, episodes=10**9,
                       env_steps=32 * 60, channels=(ChannelSpec("bsc", p_e=0.1),))  # fmt: skip
    gen = torch.Generator().manual_seed(sub_seed(cfg.seed, "agents"))
    learners = JointLearners(cfg, gen)
    start = [p.detach().clone() for p in learners.scout.q.parameters()]
    trained = run_training(cfg, learners, gen)
    assert trained.updates > 0
    after = list(learners.scout.q.parameters())
    moved = [not torch.equal(a, b) for a, b in zip(start, after, strict=True)]
    assert all(moved) if scout == "learning" else not any(moved)
    train = json.loads((save_joint(tmp_path / "run", trained, {}) / "config.json").read_text())
    train = train["train"]
    if scout == "learning":
        assert (train["train_scout"], train["scout_init_code"]) == (True, None)
    else:
        assert (train["train_scout"], train["scout_init_code"]) == (False, "hamming-hc")


def test_a_noise_curriculum_ramps_each_member_s_channel_from_noiseless_to_its_own():
    """``noise_curriculum = 0.5``: at budget fraction f each member's BSC p_e (AWGN noise
    variance) is its own times min(f / 0.5, 1); off (0), the channels are never touched."""
    from effcomm.train.guided_robot.joint import JointLearners

    for kind, level in (("bsc", "p_e"), ("awgn", "noise_var")):
        ch = ((ChannelSpec("bsc", p_e=0.2), ChannelSpec("bsc", p_e=0.1)) if kind == "bsc"
              else (ChannelSpec("awgn", snr_db=0.0), ChannelSpec("awgn", snr_db=10.0)))  # fmt: skip
        own = [0.2, 0.1] if kind == "bsc" else [1.0, 0.1]
        learners = JointLearners(_small_joint(channels=ch, noise_curriculum=0.5),
                                 torch.Generator().manual_seed(0))  # fmt: skip
        for f, ramp in ((0.0, 0.0), (0.25, 0.5), (0.5, 1.0), (0.9, 1.0), (0.1, 0.2)):
            learners.anneal(f)
            got = [getattr(e.channel, level) for e in learners.envs]
            assert got == pytest.approx([o * ramp for o in own], rel=1e-12), (kind, f)
        fixed = JointLearners(_small_joint(channels=ch), torch.Generator().manual_seed(0))
        fixed.anneal(0.0)
        assert [getattr(e.channel, level) for e in fixed.envs] == pytest.approx(own)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"noise_curriculum": 1.5}, r"noise_curriculum must be in \[0, 1\], got 1.5"),
        ({"noise_curriculum": -0.1}, r"noise_curriculum must be in \[0, 1\]"),
        ({"noise_curriculum": 0.5, "channels": (ChannelSpec("bn", snr_db=10.0, p_b=0.1),)},
         "noise_curriculum ramps .* channels must be 'bsc' or 'awgn', got \\['bn'\\]"),
    ],
)  # fmt: skip
def test_a_bad_noise_curriculum_raises_naming_it(kw, match):
    with pytest.raises(ValueError, match=match):
        _small_joint(**kw)


def test_the_ctde_scout_recipe_is_the_paper_s_with_a_centralised_target():
    for fidelity in ("quick", "default", "paper"):
        paper = default_joint_config(fidelity)
        ctde = default_joint_config(fidelity, scout_recipe="ctde")
        assert ctde == replace(paper, scout_target="guide") and paper.scout_target == "own"
        warm = default_joint_config(fidelity, scout_recipe="warm-up")
        assert paper.scout_delay_episodes == 0
        assert warm == replace(paper, scout_delay_episodes=warm.scout_delay_episodes)
        assert warm.scout_delay_episodes > 0


# ------------------------------------------- the paper's schedule: per-member credit and freeze
def _paper_schedule(**kw):
    """The paper's schedule (one env, one update per finished episode) on a tiny grid."""
    return {"L": 3, "t_max": 30, "num_envs": 1, "learning_starts": 1, "history_every": 10,
            "updates_per_episode": 1.0, "updates_per_step": 0.0, **kw}  # fmt: skip


def test_paper_schedule_gives_each_noiseless_member_its_own_episodes_of_updates():
    # delta = 0.5 makes member 1's episodes longer: the members finish at different rates.
    small = DQNConfig(hidden=(16,), batch_size=16)
    cfg = NoiselessConfig(deltas=(0.0, 0.5), episodes=40, dqn=small, **_paper_schedule())
    gen = torch.Generator().manual_seed(0)
    learners = NoiselessLearners(cfg, gen)
    trained = run_training(cfg, learners, gen)
    assert learners.dqn.optimizer.member_steps().tolist() == [40.0, 40.0]
    assert trained.updates > 40  # the members' updates did not all fall on the same steps


@pytest.mark.parametrize("guide", ["binary", "real"])
def test_paper_schedule_freezes_each_joint_member_and_scout_on_its_own_count(guide):
    kind = "bsc" if guide == "binary" else "awgn"
    ch = (ChannelSpec(kind, p_e=0.0), ChannelSpec(kind, p_e=0.3)) if guide == "binary" else (
        ChannelSpec(kind, snr_db=20.0), ChannelSpec(kind, snr_db=-5.0))  # fmt: skip
    small = DQNConfig(hidden=(16,), batch_size=16)
    cfg = JointConfig(guide=guide, channels=ch, M=3, episodes=30, scout_delay_episodes=10,
                      scout_target="guide", guide_dqn=small, scout=small,
                      guide_ddpg=DDPGConfig(hidden=(16,), batch_size=16),
                      **_paper_schedule())  # fmt: skip
    gen = torch.Generator().manual_seed(0)
    learners = JointLearners(cfg, gen)
    run_training(cfg, learners, gen)
    guide_opts = [o for o, _ in learners.optimizers()[:-1]]
    for opt in guide_opts:
        assert opt.member_steps().tolist() == [30.0, 30.0]
    # the scout learns from the update of its member's 10th episode on: 21 updates each
    assert learners.scout.optimizer.member_steps().tolist() == [21.0, 21.0]


def test_interrupted_paper_schedule_resumes_bit_for_bit_with_per_member_credit(tmp_path):
    # half an update per episode: the members' credits carry fractions across the checkpoint
    cfg = NoiselessConfig(deltas=(0.0, 0.5), episodes=80,
                          dqn=DQNConfig(hidden=(16,), batch_size=16),
                          **_paper_schedule(updates_per_episode=0.5))  # fmt: skip
    whole, resumed = _interrupted_then_resumed(train_noiseless_dqn, cfg, tmp_path)
    assert _same_weights(whole.q, resumed.q)
    assert whole.updates == resumed.updates


def test_an_orthogonal_scout_init_is_random_orthogonal_and_checked():
    """``scout_init="orthogonal"``: every member's weights orthogonal, biases zero, the target
    a copy; its greedy decoder uses more moves than PyTorch's default init on average (studies/
    README.md: 9.9 against 6.7 of 16 over 50 networks; these 20 members: 9.3 against 6.95)."""
    from effcomm.seeding import sub_seed
    from effcomm.train.guided_robot.joint import JointLearners

    def moves(cfg):
        gen = torch.Generator().manual_seed(sub_seed(cfg.seed, "agents"))
        learners = JointLearners(cfg, gen)
        return learners, learners.scout.q(learners.symbols.expand(20, -1, -1)).argmax(-1)

    channels = (ChannelSpec("bsc", p_e=0.1),) * 20
    ortho, m_ortho = moves(_small_joint(scout_init="orthogonal", channels=channels))
    _, m_default = moves(_small_joint(scout_init="network", channels=channels))
    q = ortho.scout.q
    w = q.weights[0][3]  # [7, 64]: 7 orthonormal rows of norm sqrt(2)
    assert torch.allclose(w @ w.T, 2.0 * torch.eye(7), atol=1e-5)
    assert all(bool((b == 0).all()) for b in q.biases)
    assert all(torch.equal(a, b) for a, b in zip(q.parameters(), ortho.scout.q_target.parameters(),
                                                  strict=True))  # fmt: skip
    used = [sum(len(set(row)) for row in m.tolist()) for m in (m_ortho, m_default)]  # [K, 128]
    assert used[0] > used[1]
    with pytest.raises(ValueError, match="scout_init must be 'network' or 'orthogonal'"):
        _small_joint(scout_init="he")

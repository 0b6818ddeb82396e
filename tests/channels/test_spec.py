"""ChannelSpec: a channel by value, its text syntax and its JSON round trip."""

from __future__ import annotations

import json
import math

import pytest

from effcomm.channels import AWGN, BSC, BurstNoise, ChannelSpec, Erasure, MultipleAccessAWGN
from effcomm.channels.spec import SIGMA_B


@pytest.mark.parametrize(
    ("text", "spec", "cls"),
    [
        ("bsc:0.1", ChannelSpec("bsc", p_e=0.1), BSC),
        ("AWGN:3", ChannelSpec("awgn", snr_db=3.0), AWGN),
        ("bn:5:0.2", ChannelSpec("bn", snr_db=5.0, p_b=0.2), BurstNoise),
        ("bn:5:0.2:3", ChannelSpec("bn", snr_db=5.0, p_b=0.2, sigma_b=3.0), BurstNoise),
        ("erasure:0.3", ChannelSpec("erasure", p_erase=0.3), Erasure),
        ("erasure:0.3:10", ChannelSpec("erasure", p_erase=0.3, snr_db=10.0), Erasure),
        ("mac:4", ChannelSpec("mac", snr_db=4.0), MultipleAccessAWGN),
        ("noiseless", ChannelSpec(), None),
    ],
)
def test_parse_build_and_json_round_trip(text, spec, cls):
    parsed = ChannelSpec.parse(text)
    assert parsed == spec
    if cls is not None:
        assert isinstance(parsed.build(), cls)
    assert ChannelSpec.from_dict(json.loads(json.dumps(parsed.to_dict()))) == parsed


def test_to_dict_keeps_the_kind_s_fields_and_reads_full_dicts():
    assert ChannelSpec("bsc", p_e=0.1).to_dict() == {"kind": "bsc", "p_e": 0.1}
    assert ChannelSpec("awgn").to_dict() == {"kind": "awgn", "snr_db": "inf"}
    # run folders written before the short form hold every field
    full = {"kind": "bn", "p_e": 0.0, "snr_db": "inf", "p_b": 0.1, "sigma_b": 2.0}
    assert ChannelSpec.from_dict(full) == ChannelSpec("bn", p_b=0.1)


def test_bn_from_expected_snr_is_the_channel_of_that_expected_snr():
    spec = ChannelSpec.bn_from_expected_snr(3.0, 0.2)
    direct = BurstNoise.from_expected_snr(3.0, 0.2, SIGMA_B)
    assert spec.kind == "bn" and spec.snr_db == direct.low_snr_db
    assert math.isclose(spec.build().snr_db, 3.0, abs_tol=1e-9)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("bsc", "channel must be one of"),
        ("bsc:x", "bad number"),
        ("bsc:0.7", "p_e"),
        ("qam:3", "channel must be one of"),
        ("bn:3", "channel must be one of"),
    ],
)
def test_bad_text_names_the_syntax_or_the_parameter(text, match):
    with pytest.raises(ValueError, match=match):
        ChannelSpec.parse(text)


def test_bad_kind_is_a_value_error():
    with pytest.raises(ValueError, match="channel kind must be one of"):
        ChannelSpec("rayleigh")


def test_the_burst_time_scale_parses_and_round_trips_through_a_run_folder_s_text():
    """``bn:SNR:P_B[:SIGMA_B]:message`` gives one burst state per message; the default is per
    use; ``effcomm train``'s channel text keeps the time scale (it rebuilds the same channel)."""
    from effcomm.comm.specs import build_channel, channel_spec

    per_message = ChannelSpec.parse("bn:10:0.1:message")
    assert per_message == ChannelSpec("bn", snr_db=10.0, p_b=0.1, time_scale="message")
    assert ChannelSpec.parse("bn:10:0.1:2:message").build().time_scale == "message"
    assert ChannelSpec.parse("bn:10:0.1").time_scale == "use"
    text = channel_spec(per_message.build())
    assert text == "bn:10.0:0.1:2.0:message"
    assert repr(build_channel(text)) == repr(per_message.build())
    for bad in ("bn:10:message", "bsc:0.1:message", "awgn:3:message"):
        with pytest.raises(ValueError, match="message: one burst state per message"):
            ChannelSpec.parse(bad)


def test_the_gilbert_elliott_text_gives_the_chain_of_that_stationary_p_b_and_memory():
    """``ge:SNR:P_B:P_HH[:SIGMA_B][:message]``: the chain with P(high -> high) = P_HH whose
    stationary P(high) is P_B; ``effcomm train``'s channel text rebuilds it; bad chains name the
    parameter and its range."""
    from effcomm.channels.burst import chain_with_stationary_high
    from effcomm.comm.specs import build_channel, channel_spec

    spec = ChannelSpec.parse("ge:5:0.1:0.9")
    p_lh, _ = chain_with_stationary_high(0.1, 0.9)
    assert spec == ChannelSpec("bn", snr_db=5.0, p_b=0.1, p_lh=p_lh, p_hh=0.9)
    ch = spec.build()
    assert math.isclose(ch.stationary_high, 0.1) and math.isclose(ch.mean_burst_length, 10.0)
    slow = ChannelSpec.parse("ge:5:0.2:0.8:1.5:message").build()
    assert (slow.sigma_b, slow.time_scale, slow.p_hh) == (1.5, "message", 0.8)
    assert ChannelSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
    for built in (ch, slow):
        assert repr(build_channel(channel_spec(built))) == repr(built)
    # P_HH = P_B is the paper's chain, written as bn
    assert channel_spec(ChannelSpec.parse("ge:5:0.1:0.1").build()) == "bn:5.0:0.1:2.0"
    for bad, match in (("ge:5:0.1", "channel must be one of"), ("ge:5:0.9:0.1", "p_hh must be"),
                       ("ge:5:1:0.5", "p_b must be"), ("ge:5:0.1:1", "p_hh must be")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            ChannelSpec.parse(bad)

"""How well the fixed joint scout decodes: its message error rate against hard-decision syndrome
decoding and the channel's maximum-likelihood decoder, on the same channel outputs.

The scout of the quick/default recipe is a Q network fitted to Hamming(7,4) decoding at the 128
BPSK words only (``scout_init_code="hamming-hc"``); ``"extended-hamming-hc-ml"`` also fits it on
outputs of its channel labelled by ML decoding. ``input`` is what the scout observes: the channel
output, or its scaled per-use LLR (``scout_input="llr"``, the default over bursty noise; the same
as the output over AWGN). 100K uniform messages per channel, the HC mapping; one ensemble of the
listed channels per scout kind.

    OMP_NUM_THREADS=1 .venv/bin/python studies/scout_decoders.py      # about 2 minutes
"""

from __future__ import annotations

import time

import torch

from effcomm.channels import AWGN, BurstNoise, ChannelSpec
from effcomm.codes import Hamming74, hc_mapping
from effcomm.train.guided_robot import default_joint_config, train_joint

KINDS = (
    ("hamming-hc", 1000, "output"),
    ("hamming-hc", 1000, "llr"),
    ("extended-hamming-hc-ml", 1000, "output"),
    ("extended-hamming-hc-ml", 3000, "output"),
)


def main() -> None:
    torch.set_num_threads(1)
    code, hc = Hamming74(), hc_mapping()
    message = torch.randint(0, 16, (100_000,), generator=torch.Generator().manual_seed(0))
    move = hc.message_to_move[message]
    bn = {(s, p): BurstNoise.from_expected_snr(s, p) for p in (0.1, 0.2) for s in (0.0, 20.0)}
    channels = {
        "AWGN 0 dB": (AWGN(0.0), ChannelSpec("awgn", snr_db=0.0)),
        "AWGN 20 dB": (AWGN(20.0), ChannelSpec("awgn", snr_db=20.0)),
        **{f"BN p_b={p:g}, {s:g} dB": (ch, ChannelSpec("bn", snr_db=ch.low_snr_db, p_b=p))
           for (s, p), ch in bn.items()},
    }  # fmt: skip
    print(f"{'scout kind':24s} {'fit steps':>9s} {'input':>6s} {'fit s':>6s} {'channel':20s} "
          f"{'scout':>7s} {'hard':>7s} {'ML':>7s}")  # fmt: skip
    for kind, steps, scout_input in KINDS:
        start = time.perf_counter()
        cfg = default_joint_config(
            "quick", channels=tuple(spec for _, spec in channels.values()), env_steps=512,
            scout_init_code=kind, scout_init_steps=steps, scout_input=scout_input,
        )  # fmt: skip
        team = train_joint(cfg)
        fit = time.perf_counter() - start
        for k, (name, (ch, _)) in enumerate(channels.items()):
            ch.reset()
            y = ch(code.modulate(message), generator=torch.Generator().manual_seed(1))
            errors = {
                "scout": team[k].decode(y),
                "hard": hc.message_to_move[code.decode_hard_symbols(y)],
                "ML": hc.message_to_move[ch.log_likelihood(y, code.symbols).argmax(-1)],
            }
            rate = {n: (d != move).double().mean().item() for n, d in errors.items()}
            print(f"{kind:24s} {steps:9d} {scout_input:>6s} {fit:6.0f} {name:20s} "
                  f"{rate['scout']:7.4f} {rate['hard']:7.4f} {rate['ML']:7.4f}",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()

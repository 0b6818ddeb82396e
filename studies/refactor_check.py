"""Do two versions of the library build the same trainer configs? (the check behind the
restructuring note in docs/results.md: 93 configs, all equal)

``dump`` writes, with whichever effcomm is importable, the config dict of every fidelity x guide
x channel kind x M (5, 7, 10) x REAL recipe, and of the noiseless DQN; ``compare`` rebuilds each
with today's code and says which differ. Run ``dump`` against the old checkout:

    git worktree add /tmp/old 4e111a263babc361ff9410c4e75a06b4298ec4df
    PYTHONPATH=/tmp/old/src .venv/bin/python studies/refactor_check.py dump /tmp/old_cfgs.json
    PYTHONPATH=src .venv/bin/python studies/refactor_check.py compare /tmp/old_cfgs.json
"""

from __future__ import annotations

import json
import math
import sys

from effcomm.train import guided_robot as gr

try:  # today's home of ChannelSpec; before the restructuring it lived in the trainer
    from effcomm.channels import ChannelSpec
except ImportError:
    ChannelSpec = gr.ChannelSpec

CHANNELS = {
    "bsc": (ChannelSpec("bsc", p_e=0.1), ChannelSpec("bsc", p_e=0.2)),
    "awgn": (ChannelSpec("awgn", snr_db=3.0),),
    "bn": (ChannelSpec("bn", snr_db=3.0, p_b=0.2),),
    "bninf": (ChannelSpec("bn", snr_db=math.inf, p_b=0.1),),
}


def configs() -> dict[str, object]:
    out = {}
    for fid in ("quick", "default", "paper"):
        for guide in ("binary", "real"):
            for kind, channels in CHANNELS.items():
                if guide == "real" and kind == "bsc":
                    continue
                for M in (5, 7, 10):
                    recipes = ("paper-ddpg", "max-target") if guide == "real" else ("paper-ddpg",)
                    for recipe in recipes:
                        key = f"{fid}|{guide}|{kind}|{M}|{recipe}"
                        out[key] = gr.default_joint_config(
                            fid, channels, (0.05,), guide, M, 3, recipe
                        )
        out[f"{fid}|noiseless"] = gr.default_noiseless_config(fid, (0.0, 0.05), 2)
    return out


def main() -> None:
    mode, path = sys.argv[1:3]
    if mode == "dump":
        dicts = {k: gr.config_to_dict(c) for k, c in configs().items()}
        with open(path, "w") as f:
            json.dump(dicts, f, default=str)
        print(f"wrote {len(dicts)} configs to {path}")
        return
    with open(path) as f:
        old = json.load(f)
    now = configs()
    bad = [k for k, d in old.items() if gr.config_from_dict(d) != now[k]]
    print(f"compared {len(old)} configs: {len(bad)} differ" + "".join(f"\n  {k}" for k in bad))
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()

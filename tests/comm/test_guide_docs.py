"""Every snippet of the user guide (docs/guide/*.md) runs as written, each on its own.

- Each ```python block runs alone, in a fresh namespace and an empty working folder: a block
  that silently continues an earlier one fails here with a ``NameError``.
- In each ```bash block, the ``effcomm train``, ``eval`` and ``plot`` commands run as written
  (``.venv/bin/effcomm`` is this interpreter's ``effcomm``), in order, in one working folder per
  page, as a user would type them; every other ``effcomm`` command must parse with the real
  parser (they run sweeps of minutes to hours). Install commands (``pip``, ``python3.11 -m
  venv``, ``make``) are not run.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GUIDE = ROOT / "docs" / "guide"
PYTHON = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
BASH = re.compile(r"^```bash\n(.*?)^```", re.S | re.M)
#: Optional extras a snippet may need: a block that imports a missing one is skipped.
OPTIONAL = {
    "mpe2": "mpe",
    "supersuit": "sb3",
    "stable_baselines3": "sb3",
    "torchrl": "torchrl",
    "tensordict": "torchrl",
}
#: ``effcomm`` subcommands that the test runs; the others are only parsed.
RUN = {"train", "eval", "plot"}


def _python_blocks() -> list[tuple[str, int, str]]:
    return [
        (page.name, k, code)
        for page in sorted(GUIDE.glob("*.md"))
        for k, code in enumerate(PYTHON.findall(page.read_text()))
    ]


def _commands(page: Path) -> list[list[str]]:
    """The ``effcomm`` commands of a page's bash blocks, as argument lists without the
    program (continuation lines joined, comments dropped)."""
    out = []
    for block in BASH.findall(page.read_text()):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            if words and Path(words[0]).name == "effcomm":
                out.append(words[1:])
    return out


def _missing_extra(args: list[str]) -> bool:
    """Whether a command needs an optional extra that is not installed (it is then only
    parsed): ``--algo ippo|mappo`` needs torchrl."""
    algo = args[args.index("--algo") + 1] if "--algo" in args[:-1] else "dqn"
    if algo not in ("ippo", "mappo"):
        return False
    try:
        import torchrl  # noqa: F401
    except ImportError:
        return True
    return False


def test_the_guide_has_snippets():
    # The extraction works: the guide's pages have python blocks and effcomm commands.
    assert len(_python_blocks()) >= 7
    assert any(cmd[0] == "train" for p in GUIDE.glob("*.md") for cmd in _commands(p))


@pytest.mark.parametrize(
    "page, k, code", _python_blocks(), ids=[f"{p}[{k}]" for p, k, _ in _python_blocks()]
)
def test_python_block_runs_alone(page, k, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # snippets that write files write here
    namespace: dict = {"__name__": f"guide_{Path(page).stem}_{k}"}
    try:
        exec(compile(code, f"{page}[block {k}]", "exec"), namespace)
    except ModuleNotFoundError as e:
        if e.name in OPTIONAL:
            pytest.skip(f"{e.name} not installed (pip install effcomm[{OPTIONAL[e.name]}])")
        raise


@pytest.mark.parametrize("page", sorted(GUIDE.glob("*.md")), ids=lambda p: p.name)
def test_effcomm_commands_run_or_parse(page, tmp_path):
    from effcomm.cli import _build_parser

    commands = _commands(page)
    if not commands:
        pytest.skip(f"{page.name} has no effcomm command")
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]),
        "OMP_NUM_THREADS": "1",
        "MPLBACKEND": "Agg",
    }
    for args in commands:
        if args[0] not in RUN or _missing_extra(args):
            _build_parser().parse_args(args)  # exits with status 2 on a bad command
            continue
        proc = subprocess.run(
            [sys.executable, "-m", "effcomm.cli", *args],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 0, f"effcomm {shlex.join(args)}:\n{proc.stderr}"

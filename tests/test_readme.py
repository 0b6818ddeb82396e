"""The README's Python example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_snippets_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    for block in blocks:
        exec(compile(block, str(README), "exec"), {"__name__": "__readme__"})
    out = capsys.readouterr().out
    assert "OPT (HC) at p_e = 0.1:" in out and "LB = 2.375" in out


def test_quick_start_has_the_two_commands():
    text = README.read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"^make \w+", section, flags=re.M)
    assert commands == ["make demo", "make test"]
    ci = (README.parent / ".ci" / "run").read_text()
    assert "make test" in ci


def test_make_test_runs_the_slow_tests_too():
    """CI runs `make test`: its pytest selects every test, the `slow` ones included; only
    `make test-fast` (local runs) leaves them out."""
    import tomllib

    make = (README.parent / "Makefile").read_text()
    recipes = {
        name: body for name, body in re.findall(r"^([\w-]+):[^\n]*\n((?:\t[^\n]*\n)+)", make, re.M)
    }
    (pytest_cmd,) = re.findall(r"^PYTEST :?= (.*)$", make, re.M)
    assert "$(BIN)/pytest" in pytest_cmd and "-m" not in pytest_cmd.split()
    pytest_lines = [ln.strip() for ln in recipes["test"].splitlines() if "PYTEST" in ln]
    assert pytest_lines == ["$(PYTEST)"]
    assert '$(PYTEST) -m "not slow"' in recipes["test-fast"]
    pyproject = tomllib.loads((README.parent / "pyproject.toml").read_text())
    ini = pyproject["tool"]["pytest"]["ini_options"]
    assert "-m" not in str(ini.get("addopts", "")).split()
    assert any(m.startswith("slow:") for m in ini["markers"])

"""Every ```python block of the user guide (docs/guide/*.md) runs, page by page."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
#: Optional extras a snippet may need; a page that imports a missing one is skipped.
OPTIONAL = {"mpe2": "mpe"}


def _pages() -> list[Path]:
    return sorted(GUIDE.glob("*.md"))


def test_guide_has_pages_with_snippets():
    pages = {p.name for p in _pages()}
    assert {"index.md", "channel.md", "environment.md", "agent.md", "scale.md"} <= pages
    assert sum(len(BLOCK.findall(p.read_text())) for p in _pages()) >= 6


@pytest.mark.parametrize("page", _pages(), ids=lambda p: p.name)
def test_snippets_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # snippets that write files write here
    namespace: dict = {"__name__": f"guide_{page.stem}"}
    for k, code in enumerate(BLOCK.findall(page.read_text())):
        try:
            exec(compile(code, f"{page.name}[block {k}]", "exec"), namespace)
        except ModuleNotFoundError as e:
            if e.name in OPTIONAL:
                pytest.skip(f"{e.name} not installed (pip install effcomm[{OPTIONAL[e.name]}])")
            raise

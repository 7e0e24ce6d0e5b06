"""The README's Python example runs as printed (CI runs it through this test)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_readme_has_a_python_example():
    assert _python_blocks(), "README.md lost its Python example"


def test_readme_python_example_runs():
    namespace: dict = {}
    for block in _python_blocks():
        exec(compile(block, str(README), "exec"), namespace)  # noqa: S102 - our own README
    # the example's own claims, checked: the fishhook rolls the tall SUV over, the monitor answers
    assert namespace["result"].events["rollover"] is not None
    assert namespace["status"].level in ("none", "caution", "warning")
    assert len(namespace["monitor"].black_box()) == 1

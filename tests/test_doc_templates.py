"""The report scripts' prose templates (tools/docs/templates/, filled by tools/docs/templates.py).

Without running any report: every ``templates.fill("page/part", key=...)`` call in tools/docs
names a template and gives exactly its placeholders (read from the scripts' source, so a key
left out or one too many fails here, not after a battery's hours), every template is filled
by some script, and each committed page carries the static text of its templates (a page
edited by hand, or a template edited without regenerating the page, fails).
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TOOLS = ROOT / "tools" / "docs"
sys.path.insert(0, str(TOOLS))

import stamp  # noqa: E402  (tools/docs/stamp.py)
import templates  # noqa: E402  (tools/docs/templates.py)

# templates a script fills only for some figures: the committed page need not carry them
OPTIONAL = {
    "evaluation/sensor_sets_full_missing": "sensor_set_report.py ran without the full set",
    "evaluation/nuisance_none": "evaluation_report.py's battery had nuisance runs",
    "control/some_spin_out": "control_report.py's controlled runs did not spin out",
    "control/normal_acted": "control_report.py's controllers did not act in normal driving",
    "control/fmvss_error": "control_report.py's only FMVSS 126 failure was thesis_as_printed's EKF",
    "procedures/no_screenshot": "procedures_report.py ran without Chromium",
}
# committed pages that do not carry a template's prose today: regenerate the page (and move any
# prose written into it by hand into the template) and drop the entry (the test is strict)
STALE: dict[str, str] = {}  # template -> why its page may lag it (none today)


def _names() -> list[str]:
    return sorted(
        p.relative_to(templates.TEMPLATES).with_suffix("").as_posix()
        for p in templates.TEMPLATES.rglob("*.md")
    )


def _calls() -> list[tuple[str, int, str, set[str]]]:
    """(script, line, template, keywords) of every ``templates.fill`` call in tools/docs."""
    found = []
    for script in sorted(TOOLS.glob("*.py")):
        tree = ast.parse(script.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "fill"
                and isinstance(node.func.value, ast.Name)
                and node.func.value.id == "templates"
            ):
                continue
            where = f"{script.name}:{node.lineno}"
            assert len(node.args) == 1 and isinstance(node.args[0], ast.Constant), (
                f"{where}: templates.fill takes the template's name as a literal string"
            )
            assert all(k.arg is not None for k in node.keywords), (
                f"{where}: templates.fill's figures are literal keywords (no **mapping), to be checked"
            )
            found.append((script.name, node.lineno, node.args[0].value, {k.arg for k in node.keywords}))
    return found


CALLS = _calls()


def test_there_are_templates_and_calls():
    assert len(_names()) >= 1 and len(CALLS) >= 1


@pytest.mark.parametrize("call", CALLS, ids=lambda c: f"{c[0]}:{c[1]}")
def test_each_call_gives_exactly_its_templates_placeholders(call):
    script, line, name, keys = call
    assert templates.path(name).is_file(), f"{script}:{line}: no template {templates.path(name)}"
    wanted = templates.placeholders(name)
    assert not wanted - keys, f"{script}:{line}: {name} placeholders left unfilled: {sorted(wanted - keys)}"
    assert not keys - wanted, f"{script}:{line}: figures {name} does not use: {sorted(keys - wanted)}"


@pytest.mark.parametrize("name", _names())
def test_every_template_is_filled_by_a_script(name):
    assert name in {c[2] for c in CALLS}, f"no script fills {templates.path(name)}"


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=pytest.mark.xfail(reason=STALE[n], strict=True)) if n in STALE else n
        for n in _names()
        if n not in OPTIONAL
    ],
)
def test_the_committed_page_carries_the_templates_prose(name):
    # in order, with whatever the placeholders gave between the pieces; whitespace runs and
    # the stamps' lines (tools/docs/stamp.py) aside
    page = ROOT / "docs" / f"{name.split('/')[0]}.md"
    text = _flat(stamp.strip_stamps(page.read_text(encoding="utf-8")))
    pos = 0
    for piece in templates.static_parts(name):
        piece = _flat(piece)
        if not piece:
            continue
        at = text.find(piece, pos)
        assert at >= 0, (
            f"docs/{page.name} does not carry this text of {templates.path(name).relative_to(ROOT)} "
            f"(edited by hand, or the template changed without regenerating the page): {piece[:200]!r}"
        )
        pos = at + len(piece)


def _use(tmp_path, monkeypatch, body: str) -> str:
    (tmp_path / "p").mkdir(exist_ok=True)
    (tmp_path / "p" / "t.md").write_text(body, encoding="utf-8")
    monkeypatch.setattr(templates, "TEMPLATES", tmp_path)
    return "p/t"


def test_fill_replaces_the_placeholders(tmp_path, monkeypatch):
    name = _use(tmp_path, monkeypatch, "a ${x} b ${y_2} $$5\n")
    assert templates.fill(name, x="1.50", y_2=3) == "a 1.50 b 3 $5"
    assert templates.placeholders(name) == {"x", "y_2"}
    assert templates.static_parts(name) == ["a ", " b ", " $5"]


def test_fill_refuses_a_placeholder_left_unfilled_or_a_figure_unused(tmp_path, monkeypatch):
    name = _use(tmp_path, monkeypatch, "a ${x} b ${y}\n")
    with pytest.raises(templates.TemplateError, match="left unfilled: y"):
        templates.fill(name, x="1")
    with pytest.raises(templates.TemplateError, match="does not use: z"):
        templates.fill(name, x="1", y="2", z="3")


def test_fill_refuses_an_unformatted_number(tmp_path, monkeypatch):
    name = _use(tmp_path, monkeypatch, "a ${x}\n")
    with pytest.raises(templates.TemplateError, match="formatted"):
        templates.fill(name, x=1.5)


@pytest.mark.parametrize("body", ["a $x\n", "a $ b\n", "a ${X}\n"])
def test_a_dollar_that_is_no_placeholder_is_an_error(tmp_path, monkeypatch, body):
    name = _use(tmp_path, monkeypatch, body)
    with pytest.raises(templates.TemplateError, match=r"\$"):
        templates.placeholders(name)


def test_a_template_file_ends_with_a_newline(tmp_path, monkeypatch):
    name = _use(tmp_path, monkeypatch, "a ${x}")
    with pytest.raises(templates.TemplateError, match="newline"):
        templates.fill(name, x="1")


def test_the_procedures_script_keeps_the_pages_hand_written_sections():
    """docs/procedures.md's two hand-written sections (the steering robot, the tilt table's
    lip) are marked, and the script carries them over, in order, into the page it writes."""
    import procedures_report  # tools/docs/procedures_report.py

    page = (ROOT / "docs" / "procedures.md").read_text(encoding="utf-8")
    kept = procedures_report.kept_sections(page)
    for name in procedures_report.HAND_WRITTEN:
        assert kept.count(f"<!-- {name}:begin -->") == 1 and f"<!-- {name}:end -->" in kept
    assert kept.index("## The steering robot's rate limit") < kept.index("## Tilt table (SAE J2180)")
    assert kept in page  # as they stand, byte for byte
    assert procedures_report.kept_sections("# a page without them\n") == ""

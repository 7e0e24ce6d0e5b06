"""docs/architecture.md's layer tables are what tools/docs/architecture_table.py writes today, and
tools/docs/import_graph.py finds no cycle (and would fail on one)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

pytest.importorskip("grimp")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools" / "docs"))

import architecture_table  # noqa: E402
import import_graph  # noqa: E402


def test_the_architecture_tables_are_current():
    page = (ROOT / "docs" / "architecture.md").read_text()
    assert architecture_table.render(page) == page, (
        "docs/architecture.md's tables are stale: run python tools/docs/architecture_table.py"
    )


def test_every_contract_has_its_table_and_every_module_its_row():
    page = (ROOT / "docs" / "architecture.md").read_text()
    for contract in architecture_table.contracts():
        begin, end = architecture_table.markers(contract["containers"][0])
        block = page.split(begin)[1].split(end)[0]
        layers = contract["layers"] + contract.get("exhaustive_ignores", [])
        for layer in layers:
            for name in layer.replace(":", "|").split("|"):
                assert f"| `{name.strip()}` |" in block


def test_the_package_has_no_cycle_and_no_upward_import():
    report = import_graph.check()
    assert report.cycles == [] and report.bad == [] and report.missing == []


def test_a_cycle_fails_the_check(monkeypatch, capsys):
    graph = import_graph.module_graph()
    graph["rollover.units"] = graph["rollover.units"] | {"rollover.vehicle.record"}  # vehicle imports units
    monkeypatch.setattr(import_graph, "module_graph", lambda: graph)
    monkeypatch.setattr(sys, "argv", ["import_graph.py", "--check"])
    assert import_graph.main() == 1
    assert "cycle: rollover.units -> rollover.vehicle.record -> rollover.units" in capsys.readouterr().out


def test_cycles_finds_each_elementary_cycle_once():
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a", "b"}, "d": {"a"}}
    assert sorted(import_graph.cycles(edges)) == [["a", "b", "c"], ["b", "c"]]


def test_cycles_finds_a_self_import_and_ignores_a_many_path_dag():
    assert import_graph.cycles({"a": {"a", "b"}, "b": set()}) == [["a"]]
    # 40 layers of two modules each, every module importing both of the next layer: 2**40
    # paths and no cycle (a search over every path would not finish)
    dag = {f"{i}{s}": {f"{i + 1}x", f"{i + 1}y"} for i in range(40) for s in "xy"}
    assert import_graph.cycles(dag) == []
    dag["1x"] = dag["1x"] | {"0x"}
    assert import_graph.cycles(dag) == [["0x", "1x"]]

"""``rollover compile`` (issue 28): every kernel the commands use, compiled once; afterwards the
commands compile nothing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path
from types import SimpleNamespace

import pytest

from rollover import names
from rollover.jobs import precompile
from rollover.runtime import jit as _jit

ROOT = Path(__file__).resolve().parents[1]


def test_the_kernel_groups_are_the_commands_choices():
    assert precompile.group_names() == names.KERNEL_GROUPS
    assert all(g.what and callable(g.run) for g in precompile.GROUPS)


def test_an_unknown_group_is_refused_in_one_line():
    from click.testing import CliRunner

    from rollover.cli import main

    with pytest.raises(precompile.InputError, match="unknown kernel group 'nope'; known: full-car"):
        precompile.compile_kernels(["nope"])
    result = CliRunner().invoke(main, ["compile", "--only", "nope"])
    assert result.exit_code == 2 and "'nope' is not one of" in result.output


def test_without_a_writable_cache_the_kernels_compile_in_memory_with_one_warning(monkeypatch):
    """A read-only install and a read-only home: numba finds no cache folder and raises at
    decoration time; the package warns once and compiles without a cache instead."""
    import numba

    real = numba.njit
    calls = []

    def njit(**opts):
        calls.append(opts["cache"])
        if opts["cache"]:

            def refuse(func):
                message = f"cannot cache function {func.__name__!r}: no locator available for file 'x'"
                raise RuntimeError(message)

            return refuse
        return real(**opts)

    # only the package's numba: numba itself decorates its own functions with njit too
    monkeypatch.setattr(_jit, "numba", SimpleNamespace(njit=njit))
    monkeypatch.setattr(_jit, "_warned_no_cache", False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")

        @_jit.jit
        def twice(x):
            return 2.0 * x

        @_jit.jit(model=True)
        def thrice(x):
            return 3.0 * x

    assert twice(1.5) == 3.0 and thrice(1.0) == 3.0
    assert calls == [True, False, True, False]
    assert len(caught) == 1 and "no writable numba cache folder" in str(caught[0].message)
    assert "NUMBA_CACHE_DIR" in str(caught[0].message)


def _cache_files(folder: Path) -> dict[str, tuple[int, int]]:
    """Every cache index and data file under ``folder``: size and modification time."""
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in folder.rglob("*")
        if p.suffix in (".nbi", ".nbc")
    }


@pytest.mark.slow
def test_after_rollover_compile_the_commands_compile_nothing(tmp_path):
    """In an empty cache: ``rollover compile``, then the first calls of commands; none adds or
    rewrites a cache file (a new kernel or a new specialisation of one).

    By default (the suite, CI) the main job's group: ``rollover compile --only monitor``, then
    ``rollover run`` on the sample (about a minute). With ``ROLLOVER_COMPILE_CHECK=all`` every
    group, then ``run``, ``simulate`` and ``estimate`` (minutes: it compiles everything from
    nothing, more than the suite's whole budget on two cores)."""
    from test_cli_conventions import key_problems

    full = os.environ.get("ROLLOVER_COMPILE_CHECK") == "all"
    groups = list(names.KERNEL_GROUPS) if full else ["monitor"]
    cache = tmp_path / "numba"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")

    def rollover(*args: str) -> subprocess.CompletedProcess:
        done = subprocess.run(
            [sys.executable, "-m", "rollover", *args],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=3600,
        )
        assert done.returncode == 0, (args, done.stderr[-2000:])
        return done

    only = [] if full else [arg for g in groups for arg in ("--only", g)]
    done = rollover("compile", *only, "--json")
    report = json.loads(done.stdout)
    assert key_problems(report) == []
    assert [g["group"] for g in report["groups"]] == groups
    assert sum(g["compiled"] for g in report["groups"]) > 0
    assert report["cache_dir"].startswith(str(cache))
    for group in groups:  # one line a group on stderr, with its time
        assert any(line.startswith(group) and " s " in line for line in done.stderr.splitlines()), group
    compiled = _cache_files(cache)
    assert compiled
    if full:
        rollover(
            "simulate",
            "--maneuver",
            "sine-with-dwell",
            "--speed",
            "60",
            "--duration",
            "3",
            "--sensors",
            "--out",
            "log.csv",
        )
    rollover("run", "--out", "run")
    if full:
        rollover("estimate", "log.csv", "--vehicle", "thesis", "--out", "est.csv")
    after = _cache_files(cache)
    assert sorted(set(after) - set(compiled)) == [], "new cache files: kernels rollover compile missed"
    changed = sorted(k for k in compiled if after[k] != compiled[k])
    assert changed == [], "rewritten cache indexes: specialisations rollover compile missed"


def test_the_dispatcher_census_skips_a_dead_weak_proxy():
    """gc's heap can hold a weak proxy whose object has died; counting the dispatchers must
    not touch it (isinstance on it raises ReferenceError, which stopped `rollover compile`
    run in a process that had done other work)."""
    import gc
    import weakref

    from rollover.jobs.precompile import _dispatchers

    class Thing:
        pass

    thing = Thing()
    holder = [weakref.proxy(thing)]  # a list gc tracks, holding the proxy
    del thing
    gc.collect()
    with pytest.raises(ReferenceError):
        isinstance(holder[0], int)
    assert isinstance(_dispatchers(), list)

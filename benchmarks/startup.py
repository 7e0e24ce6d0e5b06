"""What a new user waits for (issue 28): install, help, the first call of each command.

Run: python benchmarks/startup.py [--venv DIR] [--skip-install] [--json]

In fresh virtual environments under a temporary folder (or ``--venv DIR``: DIR/core and
DIR/all, kept), measured on this machine and printed beside the targets (it asserts nothing):

- the wall time of ``pip install .`` (the core) and of ``pip install ".[all]"``, each in its
  own environment, and the size of each install (``du`` of its site-packages);
- ``rollover --help``: the median wall time of 5;
- in the core environment, the first ``rollover run`` after the install (an empty numba
  cache: the package's ``__pycache__`` emptied of kernels), then, the cache emptied again,
  ``rollover compile`` and the first ``rollover run`` after it;
- the first call of every other command after ``rollover compile``: simulate, estimate, cases
  --case IV, compare-models, sensors rank, test fmvss126, vehicles, vehicle show.

Targets: the first ``rollover run`` within 20 s, every other first call within 10 s, ``--help``
within 0.5 s. ``--skip-install`` reuses the environments of ``--venv DIR`` as they are (a rerun
in minutes). Wall times on a shared machine move with its load; the CPU time (user + system
of the command and its children) is printed beside each.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HELP_S, FIRST_RUN_S, FIRST_CALL_S = 0.5, 20.0, 10.0


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(args: list[str], cwd: Path, env: dict | None = None) -> tuple[float, float, str]:
    """Run a command; its wall time, its CPU time (children included) and its output.

    Parameters
    ----------
    args : list of str
        The command.
    cwd : Path
        Working directory.
    env : dict, optional
        Environment (this one by default).

    Returns
    -------
    (float, float, str)
        Wall seconds, CPU seconds, stderr then stdout.
    """
    cpu0, t0 = _cpu_children(), time.perf_counter()
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    wall, cpu = time.perf_counter() - t0, _cpu_children() - cpu0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return wall, cpu, done.stderr + done.stdout  # progress (stderr) first, then the result


def site_packages(venv: Path) -> Path:
    """The site-packages folder of a virtual environment.

    Parameters
    ----------
    venv : Path
        The environment.

    Returns
    -------
    Path
    """
    return next((venv / "lib").glob("python3*/site-packages"))


def du_mb(path: Path) -> float:
    """Disk use of a folder [MB] (``du -sk``).

    Parameters
    ----------
    path : Path
        The folder.

    Returns
    -------
    float
    """
    out = subprocess.run(["du", "-sk", str(path)], capture_output=True, text=True, check=True).stdout
    return int(out.split()[0]) / 1024.0


def install(venv: Path, spec: str, work: Path) -> dict:
    """A fresh environment with ``spec`` installed (not editable): install time and size.

    Parameters
    ----------
    venv : Path
        Where to create it (replaced).
    spec : str
        What to install (``/path/to/repo`` or ``/path/to/repo[all]``).
    work : Path
        Working directory.

    Returns
    -------
    dict
        ``install_s``, ``install_cpu_s``, ``size_mb``.
    """
    shutil.rmtree(venv, ignore_errors=True)
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    # the pip cache as a user's second install would find it; the build isolation's setuptools too
    wall, cpu, _ = timed([str(venv / "bin" / "pip"), "install", "--quiet", spec], work)
    return {"install_s": wall, "install_cpu_s": cpu, "size_mb": du_mb(site_packages(venv))}


def clean_copy(dest: Path) -> Path:
    """The repository's sources copied to ``dest``, without build output, caches or kernels.

    pip builds a local project in its folder (``build/``, ``*.egg-info``): building from a
    copy leaves the checkout as it was, and no stale ``build/lib`` of an earlier install
    slips into the wheel.

    Parameters
    ----------
    dest : Path
        Where to copy (must not exist).

    Returns
    -------
    Path
        ``dest``.
    """
    skip = shutil.ignore_patterns(
        ".git", "build", "dist", "*.egg-info", "__pycache__", ".venv*", "out", ".*_cache", ".hypothesis"
    )
    shutil.copytree(ROOT, dest, ignore=skip)
    return dest


def clear_kernels(venv: Path) -> int:
    """Empty the installed package's numba cache (its ``__pycache__`` kernels).

    Parameters
    ----------
    venv : Path
        The environment.

    Returns
    -------
    int
        Files removed.
    """
    removed = 0
    for path in (site_packages(venv) / "rollover").rglob("*"):
        if path.suffix in (".nbi", ".nbc"):
            path.unlink()
            removed += 1
    return removed


def measure(venv: Path, work: Path) -> dict:
    """The help, the first runs and the first calls in one environment.

    Parameters
    ----------
    venv : Path
        The environment (the package installed).
    work : Path
        Working directory for the commands' outputs.

    Returns
    -------
    dict
        ``help_s`` (median of 5), ``first_run_s`` without and ``first_run_after_compile_s``
        with ``rollover compile`` before, ``compile_s``, ``first_calls`` (command -> wall,
        CPU) and ``compile_output``.
    """
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("MPLBACKEND", "Agg")
    rollover = str(venv / "bin" / "rollover")

    def run(*args: str) -> tuple[float, float, str]:
        return timed([rollover, *args], work, env)

    out: dict = {}
    run("--help")  # the interpreter's own .pyc files, once
    out["help_s"] = statistics.median(run("--help")[0] for _ in range(5))
    clear_kernels(venv)
    out["first_run_s"], out["first_run_cpu_s"], _ = run("run", "--out", "run_cold")
    clear_kernels(venv)
    out["compile_s"], out["compile_cpu_s"], out["compile_output"] = run("compile")
    out["first_run_after_compile_s"], out["first_run_after_compile_cpu_s"], _ = run(
        "run", "--out", "run_warm"
    )
    # a log for estimate, written before its first call is timed (simulate's is timed below)
    run(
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
    calls = {
        "simulate": [
            "simulate",
            "--vehicle",
            "tall_suv",
            "--maneuver",
            "fishhook",
            "--speed",
            "80",
            "--json",
        ],
        "estimate": ["estimate", "log.csv", "--vehicle", "thesis", "--observer", "ekf", "--out", "est.csv"],
        "cases --case IV": ["cases", "--case", "IV", "--json"],
        "compare-models": [
            "compare-models",
            "--vehicle",
            "tall_suv",
            "--maneuver",
            "fishhook",
            "--speed",
            "80",
        ],
        "sensors rank": ["sensors", "rank"],
        "test fmvss126": ["test", "fmvss126", "--vehicle", "thesis", "--out", "tests_out"],
        "vehicles": ["vehicles"],
        "vehicle show": ["vehicle", "show", "tall_suv"],
    }
    out["first_calls"] = {}
    for name, args in calls.items():
        wall, cpu, _ = run(*args)
        out["first_calls"][name] = {"wall_s": wall, "cpu_s": cpu}
    return out


def _line(figure: str, value: str, target: str = "", verdict: str = "") -> str:
    return f"{figure:<44} {value:>22}  {target:<10} {verdict}"


def _vs(seconds: float, target: float) -> str:
    return "met" if seconds <= target else "MISSED"


def report(installs: dict, m: dict) -> list[str]:
    """The figures as printed lines, each beside its target.

    Parameters
    ----------
    installs : dict
        ``core`` and ``all`` records of :func:`install` (or empty with ``--skip-install``).
    m : dict
        From :func:`measure`.

    Returns
    -------
    list of str
    """
    lines = [_line("figure", "wall (CPU)", "target", ""), "-" * 86]
    for name, r in installs.items():
        label = "pip install ." if name == "core" else 'pip install ".[all]"'
        lines.append(_line(label, f"{r['install_s']:.1f} s ({r['install_cpu_s']:.0f} s)"))
        lines.append(_line(f"  size of its site-packages ({name})", f"{r['size_mb']:.0f} MB"))
    lines.append(
        _line(
            "rollover --help (median of 5)",
            f"{m['help_s']:.2f} s",
            f"<= {HELP_S} s",
            _vs(m["help_s"], HELP_S),
        )
    )
    lines.append(
        _line(
            "first rollover run, no rollover compile",
            f"{m['first_run_s']:.1f} s ({m['first_run_cpu_s']:.0f} s)",
            f"<= {FIRST_RUN_S:.0f} s",
            _vs(m["first_run_s"], FIRST_RUN_S),
        )
    )
    lines.append(
        _line("rollover compile (empty cache)", f"{m['compile_s']:.1f} s ({m['compile_cpu_s']:.0f} s)")
    )
    lines.append(
        _line(
            "first rollover run after rollover compile",
            f"{m['first_run_after_compile_s']:.1f} s ({m['first_run_after_compile_cpu_s']:.1f} s)",
            f"<= {FIRST_RUN_S:.0f} s",
            _vs(m["first_run_after_compile_s"], FIRST_RUN_S),
        )
    )
    for name, r in m["first_calls"].items():
        lines.append(
            _line(
                f"first rollover {name} after compile",
                f"{r['wall_s']:.1f} s ({r['cpu_s']:.1f} s)",
                f"<= {FIRST_CALL_S:.0f} s",
                _vs(r["wall_s"], FIRST_CALL_S),
            )
        )
    lines += ["", "rollover compile printed:", *("  " + x for x in m["compile_output"].strip().splitlines())]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--venv", type=Path, default=None, help="environments DIR/core and DIR/all (kept)")
    parser.add_argument("--skip-install", action="store_true", help="reuse DIR/core as it is (needs --venv)")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = parser.parse_args()
    if args.skip_install and args.venv is None:
        parser.error("--skip-install reuses --venv DIR: give it")
    with tempfile.TemporaryDirectory(prefix="rollover-startup-") as tmp:
        base = args.venv or Path(tmp)
        work = Path(tmp) / "work"
        work.mkdir()
        installs = {}
        if not args.skip_install:
            source = clean_copy(Path(tmp) / "rollover")
            installs["core"] = install(base / "core", str(source), work)
            installs["all"] = install(base / "all", f"{source}[all]", work)
        figures = measure(base / "core", work)
    if args.json:
        print(json.dumps({"installs": installs, **figures}, indent=1))
        return
    print(f"benchmarks/startup.py on {os.cpu_count()} cores, {time.strftime('%Y-%m-%d %H:%M')}")
    print("\n".join(report(installs, figures)))


if __name__ == "__main__":
    main()

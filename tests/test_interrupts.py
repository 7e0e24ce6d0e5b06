"""Ctrl-C on every long-running command: exit 130, one line ``interrupted``, no traceback, no
crash, nothing half-written left behind.

Each test starts the command in its own session with stderr on a pseudo-terminal (so its
progress shows, as on a terminal), waits for that progress, then sends SIGINT to the whole
process group, as a terminal's Ctrl-C does (pool workers included). Before the fix a Ctrl-C
while a compiled kernel ran segfaulted the interpreter inside numba's boxing of the kernel's
arrays (exit 139, rollover.runtime.interrupts), and pool workers printed their tracebacks.
"""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(
    sys.platform != "linux" or not hasattr(os, "openpty"), reason="signals on a pseudo-terminal"
)

ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
SRC = str(Path(__file__).resolve().parents[1] / "src")


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupt(args: list[str], trigger: str, after: float, cwd: Path, timeout: float = 180.0):
    """Run ``rollover ARGS``; once stderr shows ``trigger``, wait ``after`` s and press Ctrl-C.

    Returns
    -------
    (int, str, bool)
        Exit status, stderr without terminal escapes, and whether SIGINT was sent before the
        command ended by itself.
    """
    master, slave = os.openpty()
    env = dict(os.environ, COLUMNS="120", PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen(
        [sys.executable, "-X", "faulthandler", "-m", "rollover", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=slave,
        cwd=cwd,
        env=env,
        start_new_session=True,
        # a Ctrl-C at a terminal reaches a process whose SIGINT is the default: a shell's
        # background job (a CI runner started with `&`) ignores it, and Python keeps ignoring it
        preexec_fn=_default_sigint,
    )
    os.close(slave)
    seen = b""
    start = time.monotonic()
    fire_at = None
    sent = False
    try:
        while True:
            ready, _, _ = select.select([master], [], [], 0.05)
            if ready:
                try:
                    chunk = os.read(master, 65536)
                except OSError:  # the terminal closed: the process is gone
                    chunk = b""
                seen += chunk
                if not chunk and proc.poll() is not None:
                    break
            elif proc.poll() is not None:
                break
            if fire_at is None and trigger.encode() in seen:
                fire_at = time.monotonic() + after
            if not sent and fire_at is not None and time.monotonic() >= fire_at and proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
                sent = True
            if time.monotonic() - start > timeout:
                os.killpg(proc.pid, signal.SIGKILL)
                pytest.fail(f"rollover {' '.join(args)} did not end in {timeout:.0f} s: {seen[-2000:]!r}")
        code = proc.wait(timeout=30)
    finally:
        os.close(master)
    text = ANSI.sub("", seen.decode(errors="replace")).replace("\r", "\n")
    return code, text, sent


def check(code: int, text: str, sent: bool) -> None:
    assert sent, f"the command ended before Ctrl-C: {text[-1500:]}"
    assert "Fatal Python error" not in text, text[-3000:]
    assert "Traceback" not in text, text[-3000:]
    assert "Exception ignored" not in text, text[-3000:]
    assert code == 130, (code, text[-1500:])
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    assert lines[-1].startswith("interrupted"), lines[-5:]


def leftovers(root: Path) -> list[str]:
    """Temporary or half-written files anywhere below ``root``."""
    return [str(p) for p in root.rglob("*") if ".partial-" in p.name or p.suffix == ".tmp"]


@pytest.mark.parametrize(
    "extra",
    [[], ["--model", "yaw-roll", "--method", "rk4"]],
    ids=["full-etdrk4", "yaw-roll-rk4"],
)
def test_simulate_long_run(tmp_path, extra):
    # a 2000 s run is one or more compiled calls of seconds: Ctrl-C lands inside a kernel
    out = tmp_path / "traj.csv"
    args = ["simulate", "--maneuver", "straight", "--speed", "60", "--duration", "1000", "--out", str(out)]
    code, text, sent = interrupt([*args, *extra], "simulating", 1.0, tmp_path)
    check(code, text, sent)
    assert not out.exists()
    assert leftovers(tmp_path) == []


def test_sweep(tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", "--speed", "40:90:5", "--amplitude", "100:300:50", "--workers", "2", "--out", str(out)]
    code, text, sent = interrupt(args, " runs", 1.0, tmp_path)
    check(code, text, sent)
    assert not (out / "sweep.csv").exists()
    assert leftovers(tmp_path) == []
    # nothing finished: no empty folders left; finished runs are kept for --resume, and said so
    runs = out / "runs"
    if runs.exists():
        assert any(runs.glob("*.pkl")), "an empty OUT/runs/ was left behind"
        assert "--resume" in text.splitlines()[-1] or "--resume" in text


def test_evaluate_small_battery(tmp_path):
    battery = tmp_path / "battery.toml"
    battery.write_text(
        'vehicles = ["tall_suv"]\nmaneuvers = ["fishhook"]\nbanks_deg = [0.0]\n'
        "speed_factors = [0.9, 1.1]\nseeds = [1, 2]\nduration_s = 5.0\n",
        encoding="utf-8",
    )
    out = tmp_path / "eval"
    args = ["evaluate", "--battery", str(battery), "--workers", "2", "--out", str(out)]
    code, text, sent = interrupt(args, "runs", 1.5, tmp_path)
    check(code, text, sent)
    assert not (out / "evaluation.json").exists()
    assert leftovers(tmp_path) == []


def test_fmvss126(tmp_path):
    out = tmp_path / "fmvss"
    args = ["test", "fmvss126", "--workers", "2", "--out", str(out)]
    code, text, sent = interrupt(args, "fmvss126 on", 1.5, tmp_path)
    check(code, text, sent)
    assert not out.exists() or not any(out.iterdir())
    assert leftovers(tmp_path) == []


def test_report(tmp_path):
    out = tmp_path / "report"
    args = ["report", "--quick", "--workers", "2", "--out", str(out)]
    code, text, sent = interrupt(args, "report on", 1.5, tmp_path)
    check(code, text, sent)
    assert not (out / "report.html").exists()
    assert leftovers(tmp_path) == []


def test_run_monitor(tmp_path):
    out = tmp_path / "run"
    # 0.3 s into the monitoring: with a warm numba cache the whole sample takes 1-2 s
    code, text, sent = interrupt(["run", "--out", str(out)], "monitoring", 0.3, tmp_path)
    check(code, text, sent)
    assert not (out / "summary.json").exists()
    assert leftovers(tmp_path) == []


def test_handler_holds_interrupt_in_numba_boxing():
    """The handler defers a SIGINT whose frame is numba's boxing callback, raises elsewhere."""
    from rollover.runtime import interrupts as I

    def _numba_unpickle():  # a frame named like numba's callback, in a numba module
        return sys._getframe()

    frame = _numba_unpickle()
    assert not I._unsafe_frame(frame)  # this module is not numba's
    namespace = {"__name__": "numba.core.serialize", "sys": sys}
    exec("def _numba_unpickle():\n    return sys._getframe()\n", namespace)
    assert I._unsafe_frame(namespace["_numba_unpickle"]())
    with pytest.raises(KeyboardInterrupt):
        I._safe_sigint(signal.SIGINT, sys._getframe())


def test_ctrl_c_while_the_command_line_starts(tmp_path):
    # the imports take a second or more: a Ctrl-C then printed a traceback from inside one
    code, text, sent = interrupt(["simulate", "--duration", "1"], "", 0.2, tmp_path)
    check(code, text, sent)

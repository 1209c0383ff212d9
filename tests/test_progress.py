"""Progress on long runs (issue 15 section 4): bars on stderr only, drawn when stderr is a
terminal, silent when it is not and with ``--quiet``; ``--json`` on stdout never mixed with them.

The drivers are the library's own long computations: RKMK4 and rule (111) simulations
(Fiori), continuation (step, parameter, residual), IPOPT's iterations in direct transcription,
multistart shooting (Ohsawa Example 6.3).  A "terminal" is a pseudo-terminal (``pty``) for the
command line, and a text stream that says it is one for the in-process checks.
"""

from __future__ import annotations

import fcntl
import io
import json
import os
import pty
import select
import struct
import subprocess
import sys
import termios
import time

import numpy as np
import pytest

from rollingrobots import progress


class _TTY(io.StringIO):
    def isatty(self):
        return True


def _run(fn, tty: bool, monkeypatch, quiet: bool = False) -> str:
    stream = _TTY() if tty else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setenv("TQDM_MININTERVAL", "0")      # draw every update (short runs here)
    if quiet:
        monkeypatch.setenv(progress.QUIET_ENV, "1")
    else:
        monkeypatch.delenv(progress.QUIET_ENV, raising=False)
    fn()
    return stream.getvalue()


def _simulate():
    from rollingrobots.yoke import simulations as S
    from rollingrobots.yoke.simulate import simulate

    p, raw = S.load()
    cfg = raw["simulations"]["fiori-sim1"]
    simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=1.0, n_steps=50)


def _rule111():
    from rollingrobots.yoke import simulations as S

    p, raw = S.load()
    cfg = raw["simulations"]["fiori-sim1"]
    S.rule_111(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], dt=0.01, n_steps=50, k=(0, 0, 0),
               tau=S.torque_schedule([]))


def _continuation():
    from rollingrobots.continuation import natural_parameter

    def solve(mu, guess):                  # x^2 = mu by one Newton step (the module's doctest)
        x = guess - (guess**2 - mu) / (2 * guess)
        return x, {"success": abs(x * x - mu) < 1e-3, "cost": x, "residual": abs(x * x - mu), "nodes": 1}

    natural_parameter(solve, 1.0, 1.0, 4.0, step=0.5)


def _ipopt():
    import casadi as ca

    from rollingrobots.direct import solve_trapezoidal

    x, u, w = ca.SX.sym("x", 1), ca.SX.sym("u", 1), ca.SX.sym("w", 0)
    sol = solve_trapezoidal(f=u, L=0.5 * u**2, x=x, u=u, w=w, t=np.linspace(0, 1, 21),
                            boundary=lambda xa, xb: ca.vertcat(xa[0], xb[0] - 1.0))
    assert abs(sol["cost"] - 0.5) < 1e-6       # the bar's callback leaves the solve as it was


def _multistart():
    from rollingrobots.sphero import extremals, model

    extremals.find_extremals(model.SpheroParameters.paper(), n_starts=2)


DRIVERS = {"simulation": (_simulate, "simulation"), "rule111": (_rule111, "rule 111"),
           "continuation": (_continuation, "mu = 4"), "ipopt": (_ipopt, "IPOPT"),
           "multistart": (_multistart, "multistart")}


@pytest.mark.parametrize("name", list(DRIVERS))
def test_bar_drawn_on_a_terminal_and_silent_otherwise(name, monkeypatch):
    fn, marker = DRIVERS[name]
    drawn = _run(fn, True, monkeypatch)
    assert marker in drawn, f"{name}: no bar on a terminal stderr: {drawn[-300:]!r}"
    assert _run(fn, False, monkeypatch) == "", f"{name}: output on a stderr that is not a terminal"
    assert _run(fn, True, monkeypatch, quiet=True) == "", f"{name}: output despite --quiet"


def test_json_stdout_stays_clean_while_a_bar_is_drawn_on_a_pty():
    """``reproduce fiori-sim1 --json --fast`` with stderr a pseudo-terminal: stderr gets the bar
    (carriage returns), stdout is exactly one JSON document."""
    master, slave = pty.openpty()
    # a terminal has a size (tqdm sizes its bar to it; a bare pty reports 0 columns)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop(progress.QUIET_ENV, None)
    proc = subprocess.Popen([sys.executable, "-m", "rollingrobots", "reproduce", "fiori-sim1", "--fast", "--json"],
                            stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL, env=env)
    os.close(slave)
    err = b""
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 1.0)
        if ready:
            try:
                chunk = os.read(master, 65536)
            except OSError:                  # the child closed the pty
                break
            if not chunk:
                break
            err += chunk
        elif proc.poll() is not None:
            break
    try:
        out, _ = proc.communicate(timeout=60)
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err[-2000:]
    data = json.loads(out)                    # all of stdout is one JSON document
    assert isinstance(data, dict) and data
    text = err.decode(errors="replace")
    assert "simulation" in text and "\r" in text, f"no bar on the terminal: {text[-500:]!r}"
    assert "simulation" not in out.decode()

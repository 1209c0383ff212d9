"""`make lab`: a chapter's .md opens as a notebook on the project's kernel and a cell runs (issue 15 section 2).

The test starts the server as ``make lab`` does (JupyterLab, jupytext's contents manager, root
``book/``) on 127.0.0.1 with a random token and a free port, then, through the server's REST and
websocket API only (what the Lab page itself uses):

1. GET ``/api/contents/chapters/ohsawa_kinematics.md?type=notebook``: the chapter comes back as a
   notebook whose code cells are the chapter's (compared with ``jupytext.read`` of the file);
2. POST ``/api/sessions`` opens it on the ``python3`` kernel (the venv's, ``make env``), and one
   cell is executed over the kernel's websocket: the chapter's settings changed by hand as a
   reader would (``SpheroParameters.paper(rho=0.6)``), with its printed result
   checked against an independent formula;
3. the session is deleted and the server shut down (``POST /api/shutdown``; the process is ended
   by its own pid if it lingers).

Every wait is bounded (the whole test stops within ~2 minutes) and the server's log is kept in a
temporary file, shown only on failure.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
import uuid
from pathlib import Path

import jupytext
import pytest

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
CHAPTER = "chapters/ohsawa_kinematics.md"
STARTUP_SECONDS = 60
CELL_SECONDS = 60
# as in the Makefile's `lab`: no update check, no news, no extension manager (nothing from the network)
LAB_OFFLINE = ["--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate", "--LabApp.news_url=None",
               "--LabApp.extension_manager=readonly", f"--LabApp.app_settings_dir={ROOT / 'tools' / 'lab'}"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _Server:
    def __init__(self):
        self.token = secrets.token_hex(16)
        self.port = _free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.log = tempfile.NamedTemporaryFile("w+", suffix=".log", delete=False)
        jupyter = Path(sys.executable).with_name("jupyter")
        if not jupyter.exists():
            pytest.fail(f"{jupyter} not found: the venv has no JupyterLab (make env)")
        # the same server as `make lab`, without a browser, on a port of its own
        cmd = [str(jupyter), "lab", "--no-browser", f"--ServerApp.root_dir={BOOK}", "--ServerApp.ip=127.0.0.1",
               f"--ServerApp.port={self.port}", "--ServerApp.port_retries=0",
               f"--IdentityProvider.token={self.token}", "--ServerApp.open_browser=False", *LAB_OFFLINE]
        if os.geteuid() == 0:           # CI runs as root
            cmd.append("--allow-root")
        env = dict(os.environ, JUPYTER_RUNTIME_DIR=tempfile.mkdtemp(prefix="lab-runtime-"))
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)
        self.runtime = env["JUPYTER_RUNTIME_DIR"]

    def request(self, method: str, path: str, body=None, timeout: float = 30.0):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"Authorization": f"token {self.token}",
                                              "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=timeout) as r:
            text = r.read().decode()
            return json.loads(text) if text else None

    def wait_ready(self):
        deadline = time.monotonic() + STARTUP_SECONDS
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                pytest.fail(f"the server exited with {self.proc.returncode}:\n{self.tail()}")
            try:
                return self.request("GET", "/api/status", timeout=5)
            except OSError:
                time.sleep(0.5)
        pytest.fail(f"the server did not answer within {STARTUP_SECONDS} s:\n{self.tail()}")

    def tail(self, n: int = 3000) -> str:
        self.log.flush()
        return Path(self.log.name).read_text()[-n:]

    def stop(self):
        try:
            self.request("POST", "/api/shutdown", timeout=10)
        except OSError:
            pass
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.terminate()           # our own process, by its pid
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self.log.close()
        os.unlink(self.log.name)
        shutil.rmtree(self.runtime, ignore_errors=True)


@pytest.fixture(scope="module")
def server():
    srv = _Server()
    try:
        srv.wait_ready()
        yield srv
    finally:
        srv.stop()


def _execute(srv: _Server, kernel_id: str, code: str) -> tuple[str, list[str]]:
    """Run ``code`` on the kernel through its websocket channel: (reply status, stream/result texts)."""
    from tornado import httpclient, ioloop, websocket

    async def run():
        url = f"ws://127.0.0.1:{srv.port}/api/kernels/{kernel_id}/channels"
        req = httpclient.HTTPRequest(url, headers={"Authorization": f"token {srv.token}"},
                                     connect_timeout=20, request_timeout=20)
        ws = await websocket.websocket_connect(req)
        msg_id = uuid.uuid4().hex
        ws.write_message(json.dumps({
            "header": {"msg_id": msg_id, "msg_type": "execute_request", "username": "test", "session": uuid.uuid4().hex,
                       "version": "5.3", "date": ""},
            "parent_header": {}, "metadata": {}, "channel": "shell", "buffers": [],
            "content": {"code": code, "silent": False, "store_history": True, "user_expressions": {},
                        "allow_stdin": False, "stop_on_error": True}}))
        texts, status, idle = [], None, False
        while status is None or not idle:
            raw = await ws.read_message()
            if raw is None:
                break
            msg = json.loads(raw)
            if msg.get("parent_header", {}).get("msg_id") != msg_id:
                continue
            kind = msg["msg_type"]
            if kind == "stream":
                texts.append(msg["content"]["text"])
            elif kind in ("execute_result", "display_data"):
                texts.append(msg["content"]["data"].get("text/plain", ""))
            elif kind == "error":
                texts.append("\n".join(msg["content"]["traceback"]))
            elif kind == "execute_reply":
                status = msg["content"]["status"]
            elif kind == "status" and msg["content"]["execution_state"] == "idle":
                idle = True
        ws.close()
        return status, texts

    loop = ioloop.IOLoop()
    try:
        return loop.run_sync(run, timeout=CELL_SECONDS)
    finally:
        loop.close()


def test_markdown_opens_as_jupytext_notebook_by_default(server):
    """tools/lab/overrides.json reaches the Lab: a chapter's .md opens in jupytext's notebook view."""
    plugin = server.request("GET", "/lab/api/settings/@jupyterlab/docmanager-extension:plugin")
    # overrides.json changes the schema's default (a reader's own settings may still override it)
    viewers = plugin["schema"]["properties"]["defaultViewers"]["default"]
    assert viewers.get("markdown") == "Jupytext Notebook" == viewers.get("myst"), viewers


def test_chapter_opens_as_notebook_and_a_cell_runs(server):
    model = server.request("GET", f"/api/contents/{CHAPTER}?type=notebook&content=1")
    assert model["type"] == "notebook" and model["format"] == "json", model.get("type")
    nb = model["content"]
    code = [c["source"] for c in nb["cells"] if c["cell_type"] == "code"]
    expected = [c.source for c in jupytext.read(BOOK / CHAPTER).cells if c.cell_type == "code"]
    assert code == expected and len(code) > 3, "the notebook's code cells are not the chapter's"
    assert nb["metadata"]["kernelspec"]["name"] == "python3"

    session = server.request("POST", "/api/sessions", {"path": CHAPTER, "type": "notebook", "name": "",
                                                       "kernel": {"name": "python3"}})
    try:
        kernel = session["kernel"]["id"]
        # a reader changes a parameter: the heading rate c = rho I_s / (2 w (I_s + J)) (Ohsawa (7))
        # with rho = 0.6, twice the paper's 0.3; the expected value is that formula, evaluated here
        cell = ("from rollingrobots.sphero.model import SpheroParameters\n"
                "import os\n"
                "p = SpheroParameters.paper(rho=0.6)\n"
                "print(os.getcwd())\n"
                "print(repr((p.c, p.rho, p.I_s, p.w, p.J)))\n")
        status, texts = _execute(server, kernel, cell)
        out = "".join(texts)
        assert status == "ok", out[-2000:]
        lines = out.strip().splitlines()
        assert Path(lines[0]).resolve() == (BOOK / CHAPTER).parent.resolve(), lines[0]   # the chapter's folder
        c, rho, I_s, w, J = eval(lines[1])
        assert rho == 0.6 and abs(c - rho * I_s / (2 * w * (I_s + J))) < 1e-15
        assert len(out) < 10_000
    finally:
        server.request("DELETE", f"/api/sessions/{session['id']}")

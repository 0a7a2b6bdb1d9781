"""Browser (UI) test set-up: a throw-away JupyterLab, a Voila demo server and a headless chromium.

The suite drives Debian's ``chromium`` (``/usr/bin/chromium``, or ``UI_CHROMIUM=path``) through
Playwright from PyPI; it never downloads a browser.  When the browser or Playwright is missing,
every test here is skipped and the terminal summary says, in one line, how to enable them.
``UI_REQUIRED=1`` (set by CI) turns that skip into an error, so a CI run cannot silently
lose its browser tests.

Servers
-------
``lab_server`` (session): copies ``notebooks/`` to a temporary folder (JupyterLab autosaves,
and the committed notebooks must not change), starts JupyterLab on a free 127.0.0.1 port with
a random token, ``--allow-root``, news and update checks off, isolated config/settings/
workspace/runtime folders, and tears it all down (kernels included) at the end.

``demo_server(name)`` (session factory): serves one notebook of that copy with Voila exactly as
``make demo NB=<name>`` does (:data:`DEMO_ARGS`).

Screenshots go to ``artifacts/ui/`` (git-ignored).
"""

from __future__ import annotations

import importlib.util
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import pytest

from ui_driver import NOTEBOOK_DIR

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
ARTIFACTS = ROOT / "artifacts" / "ui"
CHROMIUM = Path(os.environ.get("UI_CHROMIUM", "/usr/bin/chromium"))
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
                 "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
                 "--disable-dev-shm-usage"]
# Voila flags of the classroom mode: the Makefile's DEMO_FLAGS (`make demo`) are the same ones.
# --VoilaExecutor.timeout: nbclient, which Voila runs the notebook with, sometimes stops hearing
# a widget cell's reply (jupyter/nbclient#312; seen here as a page stuck at "Executing 30 of 32").
# The reply is found when the wait times out, so a bounded per-cell wait turns a hang into a
# delay of at most that long. Every cell of these notebooks takes well under 20 s.
DEMO_ARGS = ["--Voila.ip=127.0.0.1", "--theme=light", "--strip_sources=True", "--show_tracebacks=True",
             "--VoilaExecutor.timeout=20"]
ENABLE_HINT = ("enable with: apt-get install chromium (Debian; or set UI_CHROMIUM=/path/to/chromium) "
               "and pip install -r tests/ui-requirements.txt")


def _skip_reason() -> str | None:
    if os.environ.get("UI_TESTS", "").lower() in {"0", "off", "no", "false"}:
        return "UI_TESTS is off"
    missing = []
    if not (CHROMIUM.is_file() and os.access(CHROMIUM, os.X_OK)):
        missing.append(f"no browser at {CHROMIUM}")
    if importlib.util.find_spec("playwright") is None:
        missing.append("playwright is not installed")
    return "; ".join(missing) if missing else None


SKIP_REASON = _skip_reason()
if SKIP_REASON == "UI_TESTS is off":
    ENABLE_HINT = "unset UI_TESTS to run them"
_skipped: list[str] = []


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "ui: real-browser test (JupyterLab/Voila in headless chromium); needs /usr/bin/chromium "
                   "and tests/ui-requirements.txt")


def _is_ui(item) -> bool:
    try:
        return Path(item.path).resolve().is_relative_to(HERE)
    except (AttributeError, ValueError):
        return False


def pytest_collection_modifyitems(config, items):
    # Hooks of this conftest see the whole session's items: touch only the ones under tests/ui.
    for item in items:
        if not _is_ui(item):
            continue
        item.add_marker(pytest.mark.ui)
        if SKIP_REASON:
            if os.environ.get("UI_REQUIRED", "") not in {"", "0"}:
                raise pytest.UsageError(f"UI_REQUIRED is set but the UI tests cannot run: {SKIP_REASON}; "
                                        f"{ENABLE_HINT}")
            item.add_marker(pytest.mark.skip(reason=f"UI tests skipped: {SKIP_REASON}; {ENABLE_HINT}"))
            _skipped.append(item.nodeid)


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if _skipped:
        terminalreporter.write_line(
            f"UI tests skipped ({len(_skipped)}): {SKIP_REASON}; {ENABLE_HINT}", yellow=True)


# --------------------------------------------------------------------------- servers

def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Server:
    """A server process we started: its base URL, token, log file and process handle."""

    url: str
    token: str
    proc: subprocess.Popen
    log: Path

    def log_tail(self, n: int = 40) -> str:
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])
        except OSError:
            return "(no log)"

    def stop(self) -> None:
        # The server runs in its own session (process group): end it and its kernels, by id.
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGTERM)
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=5)
            except ProcessLookupError:
                pass
        try:  # kernels left in the group after the server exited
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def _start(cmd: list[str], env: dict, cwd: Path, log: Path, url: str, probe: str, token: str,
           timeout: float = 90) -> Server:
    fh = open(log, "wb")
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    fh.close()
    server = Server(url=url, token=token, proc=proc, log=log)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"{cmd[2]} exited with {proc.returncode}:\n{server.log_tail()}")
        try:
            with urllib.request.urlopen(url + probe, timeout=5) as r:
                if r.status == 200:
                    return server
        except OSError:
            time.sleep(0.3)
    server.stop()
    raise RuntimeError(f"{cmd[2]} did not answer on {url} within {timeout:.0f} s:\n{server.log_tail()}")


def _write_json(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


@pytest.fixture(scope="session")
def ui_workdir(tmp_path_factory):
    """A temporary copy of notebooks/ plus isolated Jupyter config, data and settings folders."""
    base = tmp_path_factory.mktemp("ui")
    nbdir = base / "notebooks"
    shutil.copytree(NOTEBOOK_DIR, nbdir, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    settings = base / "lab-settings"
    # No news/update toast, no lazy cell attachment (every cell is in the DOM), no autosave.
    _write_json(settings / "@jupyterlab" / "apputils-extension" / "notification.jupyterlab-settings",
                '{"fetchNews": "false", "checkForUpdates": false}')
    _write_json(settings / "@jupyterlab" / "notebook-extension" / "tracker.jupyterlab-settings",
                '{"windowingMode": "none"}')
    _write_json(settings / "@jupyterlab" / "docmanager-extension" / "plugin.jupyterlab-settings",
                '{"autosave": false}')
    env = dict(os.environ)
    env.update({
        "JUPYTER_CONFIG_DIR": str(base / "config"),
        "JUPYTER_DATA_DIR": str(base / "data"),
        "JUPYTER_RUNTIME_DIR": str(base / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(settings),
        "JUPYTERLAB_WORKSPACES_DIR": str(base / "workspaces"),
        "IPYTHONDIR": str(base / "ipython"),
        "MPLBACKEND": "Agg",
        "PYDEVD_DISABLE_FILE_VALIDATION": "1",
        "JUPYTER_PLATFORM_DIRS": "1",
    })
    env.pop("JUPYTER_PATH", None)
    env.pop("JUPYTER_TOKEN", None)
    return base, nbdir, env


@pytest.fixture(scope="session")
def lab_server(ui_workdir):
    """JupyterLab on a free 127.0.0.1 port serving the temporary copy of notebooks/."""
    base, nbdir, env = ui_workdir
    port, token = free_port(), secrets.token_hex(16)
    url = f"http://127.0.0.1:{port}"
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root",
           "--ip=127.0.0.1", f"--port={port}", "--ServerApp.port_retries=0",
           f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={nbdir}",
           "--LabApp.news_url=None", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
           "--LabApp.expose_app_in_browser=True", "--ServerApp.open_browser=False"]
    server = _start(cmd, env, base, base / "jupyterlab.log", url, f"/api/status?token={token}", token)
    yield server
    server.stop()


@pytest.fixture(scope="session")
def demo_server(ui_workdir):
    """Factory: ``demo_server("A_matrix_algebra.ipynb")`` -> Voila serving that notebook (cached)."""
    if importlib.util.find_spec("voila") is None:
        pytest.skip(f"UI demo test skipped: voila is not installed; {ENABLE_HINT}")
    base, nbdir, env = ui_workdir
    started: dict[str, Server] = {}

    def start(name: str) -> Server:
        if name not in started:
            port = free_port()
            url = f"http://127.0.0.1:{port}"
            cmd = [sys.executable, "-m", "voila", *DEMO_ARGS, "--no-browser", f"--port={port}",
                   "--Voila.port_retries=0", str(nbdir / name)]
            # Probe a static file: a GET of "/" would make Voila execute the notebook (in a kernel
            # of its own that keeps running when the probe times out).
            started[name] = _start(cmd, env, base, base / f"voila-{Path(name).stem}.log", url,
                                   "/voila/static/voila.js", "")
        return started[name]

    yield start
    for server in started.values():
        server.stop()


@pytest.fixture(scope="session")
def browser_context(tmp_path_factory):
    """One headless chromium (system build, fresh profile) for the whole session."""
    from playwright.sync_api import sync_playwright

    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(profile), executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS,
            viewport={"width": 1400, "height": 1000}, device_scale_factor=1)
        context.set_default_timeout(30_000)
        yield context
        context.close()


@pytest.fixture
def page(browser_context):
    page = browser_context.new_page()
    page.console_errors = []
    page.on("console", lambda m: m.type == "error" and page.console_errors.append(m.text))
    yield page
    page.close()


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS

"""The Explorer in a real browser: JupyterLab runs notebook 07, a slider moves, the periods label and the figure follow.

JupyterLab runs from this venv on a free local port with a random token and throw-away settings
(autosave off, so the run writes nothing into the notebook); Playwright's sync API drives Debian's
headless Chromium. It clears the saved outputs, runs Run → Run All Cells from the menu bar, waits for
every cell, presses an arrow key on the first slider's handle and waits for the ``lettersim-periods``
label and the figure's image (its src) to change. The screenshot goes to
``$LETTERSIM_SCREENSHOT_DIR/explorer.png``, else to pytest's tmp_path; its path is printed.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.parse
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = "notebooks/07_sampling_period_explorer.ipynb"
CHROMIUM = Path("/usr/bin/chromium")
SCREENSHOT_DIR_ENV = "LETTERSIM_SCREENSHOT_DIR"

# Bounds in seconds; a normal run takes well under all of them.
SERVER_START_S = 60  # JupyterLab answering on its port
PAGE_S = 60  # the Lab page loaded, the notebook open, its kernel idle
RUN_S = 120  # Run All Cells until every cell has run
RENDER_S = 10  # after Run All, until the panel's label and figure are on the page
CHANGE_S = 30  # a slider step until the label and the figure have changed

# User settings for the throw-away JupyterLab, by plugin.
LAB_SETTINGS = {
    "@jupyterlab/docmanager-extension/plugin": {"autosave": False},  # the run must not save outputs into notebook 07
    "@jupyterlab/notebook-extension/tracker": {"windowingMode": "none"},  # every cell stays rendered in the DOM
    "@jupyterlab/apputils-extension/notification": {"fetchNews": "false", "checkForUpdates": False},
}


@dataclass(frozen=True)
class Lab:
    """A running JupyterLab: its base URL, token, root folder and log file."""

    url: str
    token: str
    root: Path
    log: Path

    def api(self, path: str, method: str = "GET", timeout_s: float = 5.0):
        req = urllib.request.Request(self.url + path, method=method, headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(req, timeout=timeout_s) as resp:
            body = resp.read()
        return json.loads(body) if body else None

    def log_tail(self, n_lines: int = 40) -> str:
        lines = self.log.read_text(errors="replace").splitlines() if self.log.exists() else []
        return "\n".join(lines[-n_lines:])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _write_settings(folder: Path) -> None:
    for plugin, values in LAB_SETTINGS.items():
        path = folder / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values))


def _stop(proc: subprocess.Popen, lab: Lab) -> None:
    """Shut the kernels down, then SIGTERM the server's process group; SIGKILL it if it lingers."""
    if proc.poll() is None:
        try:  # kernels run in sessions of their own: end them through the API first
            for kernel in lab.api("api/kernels"):
                lab.api(f"api/kernels/{kernel['id']}", method="DELETE", timeout_s=10)
        except (OSError, ValueError):
            pass  # the server is going anyway; ipykernel's parent poller ends orphaned kernels
    for sig, wait_s in ((signal.SIGTERM, 10), (signal.SIGKILL, 5)):
        if proc.poll() is not None:
            return
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            pass


def _wait_answering(proc: subprocess.Popen, lab: Lab) -> None:
    deadline = time.monotonic() + SERVER_START_S
    while True:
        if proc.poll() is not None:
            pytest.fail(f"JupyterLab exited with code {proc.returncode} before answering; log tail:\n{lab.log_tail()}")
        try:
            lab.api("api/status", timeout_s=2)
            return
        except (OSError, ValueError):
            pass
        if time.monotonic() > deadline:
            pytest.fail(f"JupyterLab gave no answer on {lab.url} in {SERVER_START_S} s; log tail:\n{lab.log_tail()}")
        time.sleep(0.25)


@pytest.fixture
def notebook() -> Path:
    path = ROOT / NOTEBOOK
    assert path.is_file(), f"{NOTEBOOK} is missing: this test drives its Explorer"
    return path


@pytest.fixture
def browser():
    """Headless Debian Chromium under Playwright; skips only where either is absent."""
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} is absent (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("the playwright module is absent (pip install -r requirements.txt)")
    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=["--no-sandbox"])
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.fixture
def lab(tmp_path):
    """JupyterLab from this venv, rooted at the repository, answering on 127.0.0.1; always shut down."""
    port, token = _free_port(), secrets.token_hex(16)
    home = tmp_path / "jupyter"
    settings = home / "user-settings"
    _write_settings(settings)
    env = {
        **os.environ,
        # own config, data and runtime folders: no user kernelspec or setting can shadow the venv's
        "JUPYTER_CONFIG_DIR": str(home / "config"),
        "JUPYTER_DATA_DIR": str(home / "data"),
        "JUPYTER_RUNTIME_DIR": str(home / "runtime"),
        "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")]),
    }
    env.pop("MPLBACKEND", None)  # a headless Agg from the shell would hide the figures; the kernel picks inline
    cmd = [
        sys.executable,
        "-m",
        "jupyter",
        "lab",
        "--no-browser",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={token}",
        f"--ServerApp.root_dir={ROOT}",
        "--ServerApp.allow_root=True",  # CI runs as root
        f"--LabApp.user_settings_dir={settings}",
        f"--LabApp.workspaces_dir={home / 'workspaces'}",
        f"--FileCheckpoints.root_dir={home / 'checkpoints'}",  # opening a notebook checkpoints it: not in the repo
        "--LabApp.news_url=None",
        "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
    ]
    log = tmp_path / "jupyterlab.log"
    server = Lab(url=f"http://127.0.0.1:{port}/", token=token, root=ROOT, log=log)
    with log.open("wb") as log_file:
        # its own session, so the whole process group can be signalled at the end
        proc = subprocess.Popen(
            cmd,
            cwd=ROOT,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=log_file,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    try:
        _wait_answering(proc, server)
        yield server
    finally:
        _stop(proc, server)


@pytest.fixture
def screenshot_path(tmp_path) -> Path:
    folder = Path(os.environ.get(SCREENSHOT_DIR_ENV) or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder / "explorer.png"


def _assert_venv_kernel(lab: Lab) -> None:
    """Notebook 07 asks for kernel "python3": it must be this venv's Python."""
    spec = lab.api("api/kernelspecs")["kernelspecs"].get("python3")
    assert spec is not None, "JupyterLab has no python3 kernel (pip install ipykernel)"
    argv0 = spec["spec"]["argv"][0]
    # jupyter_client starts "python", "python3" or "python3.X" as the server's sys.executable, this venv's
    names = {"python", f"python{sys.version_info[0]}", "python{}.{}".format(*sys.version_info[:2])}
    assert argv0 in names or Path(argv0).resolve() == Path(sys.executable).resolve(), (
        f"the python3 kernel runs {argv0!r} (spec in {spec['resource_dir']}), not {sys.executable}"
    )


def _wait_kernel_connected(lab: Lab, path: str, timeout_s: float) -> None:
    """Wait until the notebook's kernel is idle with the page connected to it (the server's session record).

    The toolbar's indicator says "idle" before any kernel is connected, so it cannot tell.
    """
    deadline, kernel = time.monotonic() + timeout_s, None
    while time.monotonic() < deadline:
        kernel = next((s["kernel"] for s in lab.api("api/sessions") if s["path"] == path and s.get("kernel")), None)
        if kernel and kernel["execution_state"] == "idle" and kernel["connections"] > 0:
            return
        time.sleep(0.25)
    raise TimeoutError(f"no idle kernel connected to {path} within {timeout_s} s (last: {kernel})")


def _menu(page, menu: str, command: str) -> None:
    """Click a JupyterLab menu bar entry, then its item for ``command`` (lumino tags items with data-command)."""
    page.locator(".lm-MenuBar-item", has_text=re.compile(rf"^{menu}$")).click()
    item = page.locator(f'.lm-Menu-item[data-command="{command}"]')
    item.wait_for(state="visible")
    assert "lm-mod-disabled" not in (item.get_attribute("class") or ""), f"{menu} → {command} is disabled"
    item.click()


def _open_and_run_all(page, lab: Lab, notebook: Path):
    from playwright.sync_api import expect

    rel = notebook.relative_to(lab.root).as_posix()
    page.goto(f"{lab.url}lab/tree/{urllib.parse.quote(rel)}?token={lab.token}", timeout=PAGE_S * 1000)
    panel = page.locator(".jp-NotebookPanel").filter(has=page.locator(".jp-Notebook .jp-Cell"))
    expect(panel).to_be_visible(timeout=PAGE_S * 1000)
    dialog = page.locator(".jp-Dialog")
    try:
        _wait_kernel_connected(lab, rel, PAGE_S)
    except TimeoutError as exc:  # e.g. "Select Kernel": the notebook's kernel did not start
        raise TimeoutError(f"{exc}; dialog: {dialog.all_inner_texts()}") from None
    if dialog.count():
        raise RuntimeError(f"JupyterLab shows a dialog: {dialog.all_inner_texts()}")
    panel.locator(".jp-Cell .jp-InputPrompt").first.click()  # the notebook is the current widget
    # Outputs saved with the notebook can restore the panel from saved widget state: clear them first
    _menu(page, "Edit", "editmenu:clear-all")  # Clear Outputs of All Cells
    expect(panel.locator(".lettersim-periods")).to_have_count(0)
    _menu(page, "Run", "runmenu:run-all")  # Run All Cells
    started = panel.locator(".jp-InputPrompt", has_text=re.compile(r"\[(\*|\d+)\]")).first
    expect(started, "Run All Cells started no cell").to_be_visible(timeout=RENDER_S * 1000)
    return panel


def _step_first_slider(cell, n_steps: int = 3) -> None:
    """Focus the first slider's handle and press an arrow key; leftwards if the slider sits at its maximum."""
    handle = cell.locator(".widget-slider .noUi-handle").first
    handle.wait_for(state="visible")
    now, top = handle.get_attribute("aria-valuenow"), handle.get_attribute("aria-valuemax")
    key = "ArrowLeft" if now is not None and now == top else "ArrowRight"
    handle.focus()
    for _ in range(n_steps):
        handle.press(key)


def _wait_quiet(panel, snapshot, timeout_s: float, what: str, quiet_s: float = 1.0) -> None:
    """Wait until the kernel is idle, no cell is queued or running ([*]) and one has run ([n]), all of that and
    ``snapshot()`` unchanged for ``quiet_s``.

    The toolbar's indicator shows the kernel's status, which flickers to idle between cells; the
    prompts and the quiet time bridge those gaps.
    """
    indicator = panel.locator(".jp-Notebook-ExecutionIndicator")
    running = panel.locator(".jp-InputPrompt", has_text="*")
    executed = panel.locator(".jp-InputPrompt", has_text=re.compile(r"\[\d+\]"))
    deadline, last, since = time.monotonic() + timeout_s, None, time.monotonic()
    while time.monotonic() < deadline:
        now = (indicator.get_attribute("data-status"), running.count(), executed.count(), snapshot())
        if now != last:
            last, since = now, time.monotonic()
        elif now[:2] == ("idle", 0) and now[2] > 0 and time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.2)
    status = f"kernel {last[0]}, {last[1]} cell(s) queued or running, {last[2]} run" if last else "no status"
    raise TimeoutError(f"{what} did not finish within {timeout_s} s ({status})")


def _cell_errors(page, n_chars: int = 2000) -> str:
    """The stderr and tracebacks shown in the notebook, for a failure message."""
    texts = page.locator('.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.stderr"]').all_inner_texts()
    return "\n".join(texts)[-n_chars:] or "none"


def test_explorer_slider_changes_periods_label_and_figure(notebook, browser, lab, screenshot_path, capsys):
    from playwright.sync_api import expect

    _assert_venv_kernel(lab)
    saved = notebook.read_bytes()
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.set_default_timeout(PAGE_S * 1000)
    errors: list[str] = []
    page.on("console", lambda msg: errors.append(msg.text) if msg.type == "error" else None)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    t0, failure = time.monotonic(), ""
    try:
        panel = _open_and_run_all(page, lab, notebook)
        # widget messages queue behind the cells still to run: let Run All finish first, as a student would
        _wait_quiet(panel, lambda: None, RUN_S, "Run All Cells")
        t_run = time.monotonic() - t0
        label = panel.locator(".lettersim-periods").first
        expect(label).to_have_text(re.compile(r"\S"), timeout=RENDER_S * 1000)
        cell = panel.locator(".jp-Cell").filter(has=page.locator(".lettersim-periods")).first
        figure = cell.locator(".jp-OutputArea img").first
        expect(figure).to_be_visible(timeout=RENDER_S * 1000)
        text, src = label.inner_text(), figure.get_attribute("src")

        _step_first_slider(cell)
        expect(label).not_to_have_text(text, timeout=CHANGE_S * 1000)
        expect(figure).to_be_visible(timeout=CHANGE_S * 1000)
        expect(figure).not_to_have_attribute("src", src, timeout=CHANGE_S * 1000)
        # every step drawn before the screenshot
        _wait_quiet(panel, lambda: (label.inner_text(), figure.get_attribute("src")), CHANGE_S, "the slider's redraw")
        t_change = time.monotonic() - t0 - t_run
        cell.scroll_into_view_if_needed()
        page.screenshot(path=screenshot_path)
    except Exception as exc:  # failed below, outside this block: no chained traceback repeating the page's tree
        shot = screenshot_path.with_name("explorer-failure.png")
        try:
            page.screenshot(path=shot)
        except Exception as shot_exc:  # the page itself may be gone
            shot = f"none ({shot_exc})"
        gist = str(exc).split("Aria snapshot:")[0].strip()  # Playwright appends the page's accessibility tree
        failure = (
            f"{type(exc).__name__}: {gist}\nscreenshot: {shot}\nbrowser errors: {errors[-10:]}\n"
            f"errors in the notebook:\n{_cell_errors(page)}\nJupyterLab log tail:\n{lab.log_tail()}"
        )
    if failure:
        pytest.fail(failure, pytrace=False)
    with capsys.disabled():  # to stderr: an xdist worker's stdout goes nowhere, its stderr to the terminal
        print(
            f"\nExplorer: {text!r} -> {label.inner_text()!r}; Run All done {t_run:.1f} s after opening, "
            f"slider steps drawn in {t_change:.1f} s; screenshot: {screenshot_path}",
            file=sys.stderr,
        )
    assert notebook.read_bytes() == saved, "the browser run wrote into the notebook"

"""One headless Chromium for the whole process, driven through Playwright's sync API.

Launching takes about a second, so the browser is started on first use, reused by every browser
renderer (each its own canvas and device on one page) and closed at exit. The page is served by
Playwright's request routing from a made-up ``http://localhost/`` origin, with no server and no
network: ``localhost`` is a secure context, which ``navigator.gpu`` requires, and a classic
``<script src>`` loads the package's JavaScript as it is on disk.

Chromium comes from the system (``apt-get install chromium``; Playwright's own browser download
is not used): the ``WGPU_LIGHTING_CHROMIUM`` environment variable, else ``chromium``,
``chromium-browser`` or ``google-chrome`` on the PATH.
"""

from __future__ import annotations

import atexit
import os
import queue
import shutil
import threading
from importlib.resources import files
from typing import Any

from ...errors import BackendUnavailable, RenderError

CHROMIUM_ENV = "WGPU_LIGHTING_CHROMIUM"
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
INSTALL_CHROMIUM = f"apt-get install chromium (or set {CHROMIUM_ENV} to a Chromium executable)"
INSTALL_PLAYWRIGHT = "pip install 'wgpu-lighting[browser]'"
CHROMIUM_ARGS = ("--no-sandbox", "--enable-unsafe-webgpu")
"""--no-sandbox: the sandbox cannot start as root in a container; --enable-unsafe-webgpu: Linux
Chromium ships WebGPU behind this flag."""
ORIGIN = "http://localhost/wgpu-lighting/"
SCRIPTS = ("webgpu.js", "webgl2.js", "bridge.js")
PAGE = "<!doctype html><meta charset=utf-8><title>wgpu-lighting</title>" + "".join(
    f'<script src="{ORIGIN}{name}"></script>' for name in SCRIPTS
)
CALL_TIMEOUT_MS = 600_000
"""One frame of a big mesh on SwiftShader takes seconds, never minutes."""


def chromium_path() -> str:
    """The Chromium executable to launch, or BackendUnavailable saying how to get one."""
    chosen = os.environ.get(CHROMIUM_ENV)
    if chosen:
        if not (os.path.isfile(chosen) and os.access(chosen, os.X_OK)):
            raise BackendUnavailable(f"{CHROMIUM_ENV}={chosen} is not an executable file")
        return chosen
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    raise BackendUnavailable(f"no Chromium found ({', '.join(CHROMIUM_NAMES)} on the PATH): {INSTALL_CHROMIUM}")


def script_text(name: str) -> str:
    """One JavaScript file of ``backends/browser/js/``."""
    return files(__package__).joinpath("js", name).read_text(encoding="utf-8")


class BrowserSession:
    """A launched Chromium with the renderer page open, driven from a thread of its own: Playwright's
    sync API belongs to the thread that starts it and refuses a second one on the same thread, so
    keeping it off the caller's thread lets any thread draw (one call at a time) and leaves the
    caller's free for its own Playwright (the live page's tests open pages of their own)."""

    def __init__(self) -> None:
        try:
            import playwright.sync_api  # noqa: F401 - checked here, used on the session's thread
        except ImportError as error:
            raise BackendUnavailable(f"playwright is not installed ({error}); {INSTALL_PLAYWRIGHT}") from None
        self.executable = chromium_path()
        self.version = ""
        self.lock = threading.Lock()
        self._requests: queue.Queue = queue.Queue()
        self._started: queue.Queue = queue.Queue()
        self._thread = threading.Thread(target=self._run, name="wgpu-lighting browser", daemon=True)
        self._thread.start()
        failure = self._started.get()
        if failure is not None:
            self._thread.join(timeout=10)
            raise BackendUnavailable(f"cannot start Chromium ({self.executable}): {failure}")

    # --- the session's thread -------------------------------------------------------------------

    def _run(self) -> None:
        from playwright.sync_api import Error as PlaywrightError
        from playwright.sync_api import sync_playwright

        try:
            playwright = sync_playwright().start()
        except Exception as error:  # reported to the starting thread, never lost
            self._started.put(_first_line(error))
            return
        try:
            browser = playwright.chromium.launch(
                executable_path=self.executable, args=list(CHROMIUM_ARGS), headless=True
            )
            self.version = browser.version
            page = browser.new_page()
            page.set_default_timeout(CALL_TIMEOUT_MS)
            page.route(f"{ORIGIN}**", self._serve)
            page.goto(f"{ORIGIN}index.html")
            page.wait_for_function("() => globalThis.WgpuLightingBridge !== undefined")
        except PlaywrightError as error:
            self._started.put(_first_line(error))
            playwright.stop()
            return
        self._started.put(None)
        while True:
            request = self._requests.get()
            if request is None:
                break
            expression, arguments, reply = request
            try:
                reply.put((True, page.evaluate(expression, arguments)))
            except PlaywrightError as error:
                reply.put((False, _first_line(error)))
            except Exception as error:  # any failure goes back to the caller
                reply.put((False, f"{type(error).__name__}: {error}"))
        for stop in (browser.close, playwright.stop):
            try:
                stop()
            except Exception:  # at exit the browser may be gone already
                pass

    def _serve(self, route: Any) -> None:
        name = route.request.url.removeprefix(ORIGIN)
        if name == "index.html":
            route.fulfill(status=200, content_type="text/html", body=PAGE)
        elif name in SCRIPTS:
            route.fulfill(status=200, content_type="text/javascript", body=script_text(name))
        else:
            route.fulfill(status=404, body="")

    # --- any thread -------------------------------------------------------------------------------

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def call(self, function: str, *arguments: Any) -> Any:
        """``WgpuLightingBridge.<function>(...arguments)`` in the page; a JavaScript error comes
        back as a RenderError with its message."""
        if not self.alive:
            raise RenderError("the browser is closed")
        reply: queue.Queue = queue.Queue()
        with self.lock:
            self._requests.put((f"(args) => WgpuLightingBridge.{function}(...args)", list(arguments), reply))
            ok, value = reply.get()
        if not ok:
            raise RenderError(f"in the browser: {value}")
        return value

    def close(self) -> None:
        """Close the browser and stop Playwright; closing twice is fine."""
        if self.alive:
            self._requests.put(None)
            self._thread.join(timeout=30)


def _first_line(error: Exception) -> str:
    # Playwright appends a call log after the message; the message is what the user needs
    text = str(error).split("Call log:")[0].strip()
    return text.removeprefix("Error: ").strip()


_SESSION: BrowserSession | None = None
_SESSION_LOCK = threading.Lock()


def browser_session() -> BrowserSession:
    """The process's browser session, launched on first use and closed at exit."""
    global _SESSION
    with _SESSION_LOCK:
        if _SESSION is None or not _SESSION.alive:
            _SESSION = BrowserSession()
            atexit.register(_SESSION.close)
        return _SESSION

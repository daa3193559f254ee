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
    """A launched Chromium with the renderer page open. Playwright's sync API belongs to the thread
    that started it, so a session serves that thread only (the others get a RenderError)."""

    def __init__(self) -> None:
        try:
            from playwright.sync_api import Error as PlaywrightError
            from playwright.sync_api import sync_playwright
        except ImportError as error:
            raise BackendUnavailable(f"playwright is not installed ({error}); {INSTALL_PLAYWRIGHT}") from None
        executable = chromium_path()
        self._error_type: type[Exception] = PlaywrightError
        self._thread = threading.get_ident()
        self.lock = threading.RLock()
        self._playwright: Any = sync_playwright().start()
        self._browser: Any = None
        try:
            self._browser = self._playwright.chromium.launch(
                executable_path=executable, args=list(CHROMIUM_ARGS), headless=True
            )
            self.version = self._browser.version
            self.page = self._browser.new_page()
            self.page.set_default_timeout(CALL_TIMEOUT_MS)
            self.page.route(f"{ORIGIN}**", self._serve)
            self.page.goto(f"{ORIGIN}index.html")
            self.page.wait_for_function("() => globalThis.WgpuLightingBridge !== undefined")
        except PlaywrightError as error:
            self.close()
            raise BackendUnavailable(f"cannot start Chromium ({executable}): {_first_line(error)}") from None
        self.executable = executable

    def _serve(self, route: Any) -> None:
        name = route.request.url.removeprefix(ORIGIN)
        if name == "index.html":
            route.fulfill(status=200, content_type="text/html", body=PAGE)
        elif name in SCRIPTS:
            route.fulfill(status=200, content_type="text/javascript", body=script_text(name))
        else:
            route.fulfill(status=404, body="")

    @property
    def alive(self) -> bool:
        return getattr(self, "_browser", None) is not None and self._browser.is_connected()

    def call(self, function: str, *arguments: Any) -> Any:
        """``WgpuLightingBridge.<function>(...arguments)`` in the page; a JavaScript error comes
        back as a RenderError with its message."""
        if threading.get_ident() != self._thread:
            raise RenderError("the browser session is driven from the thread that started it")
        if not self.alive:
            raise RenderError("the browser is closed")
        with self.lock:
            try:
                return self.page.evaluate(f"(args) => WgpuLightingBridge.{function}(...args)", list(arguments))
            except self._error_type as error:
                raise RenderError(f"in the browser: {_first_line(error)}") from None

    def close(self) -> None:
        """Close the browser and stop Playwright; closing twice is fine."""
        browser, self._browser = getattr(self, "_browser", None), None
        playwright, self._playwright = getattr(self, "_playwright", None), None
        for stop in (browser.close if browser else None, playwright.stop if playwright else None):
            try:
                if stop is not None:
                    stop()
            except Exception:  # at exit the browser may be gone already
                pass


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

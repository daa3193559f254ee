"""One headless Chromium for the whole process, driven through Playwright's sync API.

Launching takes about a second, so the browser is started on first use, reused by every browser
renderer (each its own canvas and device on one page) and closed at exit. The page is served by
Playwright's request routing from a made-up ``http://localhost/`` origin, with no server and no
network: ``localhost`` is a secure context, which ``navigator.gpu`` requires, and a classic
``<script src>`` loads the package's JavaScript as it is on disk.

Chromium comes from the system (``apt-get install chromium``; Playwright's own browser download
is not used): the ``WGPU_LIGHTING_CHROMIUM`` environment variable, else ``chromium``,
``chromium-browser`` or ``google-chrome`` on the PATH.

A program that never answers (a wrong ``WGPU_LIGHTING_CHROMIUM``, a browser stuck at start) is
given START_TIMEOUT_S seconds (``WGPU_LIGHTING_BROWSER_START_TIMEOUT`` overrides), then it and
Playwright's driver are killed and the backend is unavailable, naming both. A SIGTERM of this
process kills them too: Playwright launches the browser in a process group of its own and its
driver outlives a parent that dies by a signal, so neither would otherwise end.
"""

from __future__ import annotations

import atexit
import os
import queue
import shutil
import signal
import threading
from collections.abc import Callable
from importlib.resources import files
from typing import Any, TypeVar

from ...errors import BackendUnavailable, RenderError

T = TypeVar("T")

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
DRIVER_STOP_S = 5.0
"""Seconds Playwright's driver is given to stop once its browser is killed, before it is killed too."""
START_TIMEOUT_ENV = "WGPU_LIGHTING_BROWSER_START_TIMEOUT"
START_TIMEOUT_S = 60.0
"""Seconds from launching Chromium to its page being ready. It takes 1 to 3 s here (SwiftShader,
2 cores); 60 leaves room for a loaded machine and still ends a wait on a program that never answers."""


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


def start_timeout() -> float:
    """START_TIMEOUT_S, or the seconds ``WGPU_LIGHTING_BROWSER_START_TIMEOUT`` gives."""
    text = os.environ.get(START_TIMEOUT_ENV, "").strip()
    if not text:
        return START_TIMEOUT_S
    try:
        seconds = float(text)
    except ValueError:
        seconds = float("nan")
    if not 0.0 < seconds < float("inf"):
        raise BackendUnavailable(f"{START_TIMEOUT_ENV}={text!r} is not a number of seconds > 0")
    return seconds


def script_text(name: str) -> str:
    """One JavaScript file of ``backends/browser/js/``."""
    return files(__package__).joinpath("js", name).read_text(encoding="utf-8")


class BrowserSession:
    """A launched Chromium with the renderer page open, driven from a thread of its own: Playwright's
    sync API belongs to the thread that starts it and refuses a second one on the same thread, so
    keeping it off the caller's thread lets any thread draw (one call at a time) and leaves the
    caller's free for its own Playwright. A caller's own pages in this Chromium go through
    :meth:`run`, on the session's thread (the page tests open theirs so: one browser a process)."""

    def __init__(self) -> None:
        try:
            import playwright.sync_api  # noqa: F401 - checked here, used on the session's thread
        except ImportError as error:
            raise BackendUnavailable(f"playwright is not installed ({error}); {INSTALL_PLAYWRIGHT}") from None
        self.executable = chromium_path()
        timeout = start_timeout()
        self.version = ""
        self.lock = threading.Lock()
        self._requests: queue.Queue = queue.Queue()
        self._started: queue.Queue = queue.Queue()
        self._browser: Any = None  # Playwright's Browser and the renderers' page, once started
        self._page: Any = None
        self._thread = threading.Thread(target=self._run, name="wgpu-lighting browser", daemon=True)
        self._children_before = set(_children(os.getpid()))
        _kill_on_terminate()
        _LIVE_SESSIONS.add(self)
        self._thread.start()
        try:
            failure = self._started.get(timeout=timeout)
        except queue.Empty:
            failure = (
                f"it did not start within {timeout:g} s (START_TIMEOUT_S; {START_TIMEOUT_ENV} sets another, "
                "in seconds); it and Playwright's driver were stopped"
            )
            self.kill_processes()
        if failure is not None:
            _LIVE_SESSIONS.discard(self)
            self._thread.join(timeout=10)
            raise BackendUnavailable(f"cannot start Chromium ({self.executable}): {failure}")

    # --- the session's thread -------------------------------------------------------------------

    def _run(self) -> None:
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
        except Exception as error:  # PlaywrightError, or the driver's connection lost when it was killed
            self._started.put(_first_line(error))
            try:
                playwright.stop()
            except Exception:  # the driver is gone already
                pass
            return
        self._browser, self._page = browser, page
        self._started.put(None)
        while True:
            request = self._requests.get()
            if request is None:
                break
            work, reply = request
            try:
                reply.put((True, work(browser, page)))
            except Exception as error:  # any failure goes back to the caller, who raises it
                reply.put((False, error))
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
        from playwright.sync_api import Error as PlaywrightError

        expression = f"(args) => WgpuLightingBridge.{function}(...args)"
        try:
            return self._on_thread(lambda browser, page: page.evaluate(expression, list(arguments)))
        except PlaywrightError as error:
            raise RenderError(f"in the browser: {_first_line(error)}") from None
        except RenderError:
            raise
        except Exception as error:
            raise RenderError(f"in the browser: {type(error).__name__}: {error}") from None

    def run(self, function: Callable[[Any], T]) -> T:
        """``function(browser)`` on the session's thread, with its Playwright ``Browser``: a
        caller's own pages in this Chromium (the live page's tests open theirs so) rather than a
        second launch. Its result or its exception comes back. The Playwright objects it makes
        belong to the session's thread: use them only inside another ``run``."""
        return self._on_thread(lambda browser, page: function(browser))

    def _on_thread(self, work: Callable[[Any, Any], T]) -> T:
        """``work(browser, renderer_page)`` on the session's thread, one call at a time."""
        if not self.alive:
            raise RenderError("the browser is closed")
        if threading.current_thread() is self._thread:
            return work(self._browser, self._page)  # a run's own callback: it holds the lock already
        reply: queue.Queue = queue.Queue()
        with self.lock:
            self._requests.put((work, reply))
            ok, value = reply.get()
        if not ok:
            raise value
        return value

    def close(self) -> None:
        """Close the browser and stop Playwright; closing twice is fine. A browser that does not
        close within 30 s is killed, with the driver."""
        if self.alive:
            self._requests.put(None)
            self._thread.join(timeout=30)
        if self.alive:
            self.kill_processes()
        _LIVE_SESSIONS.discard(self)

    def kill_processes(self) -> None:
        """Kill the Playwright driver this session started and every browser it launched (each
        in its process group, which holds Chromium's helpers): for a browser that does not answer
        and for a SIGTERM, where Playwright itself would leave them running."""
        drivers = [pid for pid in _children(os.getpid()) if pid not in self._children_before and _is_driver(pid)]
        for driver in drivers:
            for browser in _children(driver):
                _kill_group(browser)
        # the browser gone, Playwright's call fails and the session's thread stops the driver itself
        # (killed under it, its reader would print an asyncio "exception was never retrieved"); a
        # started session's thread waits for requests, and the None ends its loop
        self._requests.put(None)
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=DRIVER_STOP_S)
        for driver in drivers:
            _kill(driver)


def _first_line(error: Exception) -> str:
    # Playwright appends a call log after the message; the message is what the user needs
    text = str(error).split("Call log:")[0].strip()
    return text.removeprefix("Error: ").strip()


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``, read from /proc (Linux); none elsewhere."""
    found: list[int] = []
    try:
        names = os.listdir("/proc")
    except OSError:
        return found
    for name in names:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as file:
                fields = file.read().rsplit(b")", 1)[1].split()  # the name in parentheses may hold spaces
        except (OSError, IndexError):
            continue  # ended meanwhile
        if len(fields) > 1 and int(fields[1]) == pid:
            found.append(int(name))
    return found


def _is_driver(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as file:
            return b"run-driver" in file.read()
    except OSError:
        return False


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:  # already gone
        pass


def _kill_group(pid: int) -> None:
    """Kill ``pid`` and, when it leads a process group of its own (Playwright launches the browser
    so), the whole group."""
    try:
        if os.getpgid(pid) == pid:
            os.killpg(pid, signal.SIGKILL)
            return
    except OSError:
        pass
    _kill(pid)


_LIVE_SESSIONS: set[BrowserSession] = set()
_TERMINATE_HANDLER_SET = False


def _kill_on_terminate() -> None:
    """On SIGTERM, kill every live session's driver and browsers, then end as the signal would
    have (the handler before ours runs, or the default action). Set from the main thread only,
    as Python allows; elsewhere the default stays."""
    global _TERMINATE_HANDLER_SET
    if _TERMINATE_HANDLER_SET or threading.current_thread() is not threading.main_thread():
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous is signal.SIG_IGN:
        return

    def on_terminate(signum: int, frame: Any) -> None:
        for session in list(_LIVE_SESSIONS):
            session.kill_processes()
        if callable(previous):
            previous(signum, frame)
            return
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)

    signal.signal(signal.SIGTERM, on_terminate)
    _TERMINATE_HANDLER_SET = True


_SESSION: BrowserSession | None = None
_SESSION_LOCK = threading.Lock()
_START_FAILURE: BackendUnavailable | None = None


def browser_session() -> BrowserSession:
    """The process's browser session, launched on first use and closed at exit."""
    global _SESSION, _START_FAILURE
    with _SESSION_LOCK:
        if _START_FAILURE is not None:  # a browser that did not answer once is not waited for again
            raise _START_FAILURE
        if _SESSION is None or not _SESSION.alive:
            try:
                _SESSION = BrowserSession()
            except BackendUnavailable as error:
                if "did not start within" in str(error):
                    _START_FAILURE = error
                raise
            atexit.register(_SESSION.close)
        return _SESSION

"""The test process's one Chromium, for the page tests' own pages (issue 28): the browser
backends' session (backends/browser/session.py) launches it and drives Playwright on a thread of
its own, and a Playwright object answers only on the thread that made it. ``OnSessionThread``
wraps such an object so that a test uses it as it would its own: each call runs on the session's
thread (BrowserSession.run) and a Playwright object it returns comes back wrapped. A callback a
test hands to Playwright (``page.on("console", ...)``) runs on the session's thread, with its
arguments as Playwright gives them."""

from __future__ import annotations

from typing import Any

from playwright._impl._sync_base import SyncBase

from wgpu_lighting.backends.browser.session import BrowserSession


class OnSessionThread:
    """A Playwright object (a Browser, Page, Locator, Mouse...) used from any thread."""

    def __init__(self, session: BrowserSession, target: Any):
        self._session = session
        self._target = target

    def __getattr__(self, name: str) -> Any:
        value = self._session.run(lambda _browser: getattr(self._target, name))
        if callable(value):
            return lambda *args, **kwargs: self._wrap(
                self._session.run(lambda _browser: value(*_unwrapped(args), **_unwrapped(kwargs)))
            )
        return self._wrap(value)

    def _wrap(self, value: Any) -> Any:
        if isinstance(value, SyncBase):
            return OnSessionThread(self._session, value)
        if isinstance(value, list) and any(isinstance(item, SyncBase) for item in value):
            return [self._wrap(item) for item in value]
        return value

    def __repr__(self) -> str:
        return f"OnSessionThread({self._target!r})"


def _unwrapped(arguments: Any) -> Any:
    """Arguments with wrapped objects given back as Playwright's own (for a call on its thread)."""
    if isinstance(arguments, OnSessionThread):
        return arguments._target
    if isinstance(arguments, tuple | list):
        return type(arguments)(_unwrapped(item) for item in arguments)
    if isinstance(arguments, dict):
        return {key: _unwrapped(value) for key, value in arguments.items()}
    return arguments


def session_browser(session: BrowserSession) -> OnSessionThread:
    """The session's Browser, usable from the caller's thread."""
    return OnSessionThread(session, session.run(lambda browser: browser))

"""The project's exceptions.

Every rejected input raises :class:`SceneError` with the path of the offending value
(``lights[2].spot_cutoff``) and the rule it broke, so a user can find it in a TOML file or in
code without reading a traceback.
"""

from __future__ import annotations


class LightingError(Exception):
    """Base class of every error this package raises on purpose."""


class SceneError(LightingError, ValueError):
    """A scene, a mesh or an option holds a value that breaks a rule.

    ``path`` is where the value lives (``objects[0].material.shininess``), ``rule`` what is wrong
    with it. ``str(error)`` is ``"path: rule"``.
    """

    def __init__(self, path: str, rule: str):
        self.path = path
        self.rule = rule
        super().__init__(f"{path}: {rule}" if path else rule)

    def under(self, prefix: str) -> "SceneError":
        """The same error seen from a containing value: ``lights[2]`` + ``spot_cutoff``."""
        if not prefix:
            return self
        joined = f"{prefix}.{self.path}" if self.path and not self.path.startswith("[") else f"{prefix}{self.path}"
        return SceneError(joined, self.rule)


class BackendUnavailable(LightingError, RuntimeError):
    """A rendering backend cannot start here; the message says what to install."""


class RenderError(LightingError, RuntimeError):
    """A backend failed while rendering (device lost, size beyond the adapter's limits, ...)."""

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

    def under(self, prefix: str) -> SceneError:
        """The same error seen from a containing value: ``lights[2]`` + ``spot_cutoff``."""
        if not prefix:
            return self
        joined = f"{prefix}.{self.path}" if self.path and not self.path.startswith("[") else f"{prefix}{self.path}"
        return SceneError(joined, self.rule)


class BackendUnavailable(LightingError, RuntimeError):
    """A rendering backend cannot start here; the message says what to install."""


class MissingDependency(LightingError, RuntimeError):
    """A Python module this package relies on (directly, or a library's optional one) is not
    installed: a fault of the installation, not of the user's input; the message names the
    module and the pip install."""


class RenderError(LightingError, RuntimeError):
    """A backend failed while rendering (device lost, size beyond the adapter's limits, ...)."""


class InvertedWindingWarning(UserWarning):
    """A closed mesh is wound clockwise seen from outside, and its normals follow the winding
    (inwards): it is lit from inside and looks dark. Issued by
    :func:`wgpu_lighting.scene.meshes.resolve_mesh`; the CLI prints it as one line."""


def image_size(size) -> tuple[int, int]:
    """(width, height) from ``size``, or a RenderError before anything is allocated: sizes must
    be whole numbers of at least 1 (each backend's largest side is its Capabilities.max_size,
    checked against the plan before it draws)."""
    try:
        width, height = (int(v) for v in size)
        if (width, height) != tuple(size):
            raise ValueError
    except (TypeError, ValueError):
        raise RenderError(f"size {size!r} is not two whole numbers (width, height)") from None
    if width < 1 or height < 1:
        raise RenderError(f"size {width}x{height}: width and height must be at least 1")
    return width, height

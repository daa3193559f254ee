"""The live lecture page (``wgpu-lighting live``): the lecture's scenes rendered in the browser by
WebGPU and WebGL2 side by side, under controls for every parameter the lecture talks about.

:mod:`.bundle` builds what the page knows (layout offsets, shader variants, meshes, presets) as
JSON; :mod:`.controls` names the controls by their TOML paths; :mod:`.page` writes the folder.
The page's own JavaScript is in ``js/``; the renderer it drives is the browser backends'
(``backends/browser/js``), inlined at build time.
"""

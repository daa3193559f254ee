"""The conformance run (issue 26): every scene on every backend judged by the float64 reference,
with expectations, shards, a merge across machines, worker processes or a Dask cluster, and a
pytest plugin for a user's own images (docs/conformance.md).

- :mod:`.run`: the cases, how one is judged, and where they run (here, processes, Dask);
- :mod:`.expectations`: the expectations TOML (expected failures, skips, flaky cases);
- :mod:`.results`: the versioned results JSON (``results.schema.json``), its merge and writing;
- :mod:`.page`: the HTML matrix;
- :mod:`.command`: ``wgpu-lighting conformance`` and ``conformance merge``;
- :mod:`.pytest_plugin`: the ``lighting_backend`` fixture and ``assert_lit_like`` (a pytest11 entry point).
"""

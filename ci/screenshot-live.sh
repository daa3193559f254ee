#!/usr/bin/env bash
# Write the live lecture page and take a 1024x768 headless-Chromium screenshot of it, opened
# from disk as a lecture-hall laptop would (docs/images/live.png is made this way).
#
#   ci/screenshot-live.sh [OUT.png] [PRESET]
#
# Writes the page into out/live and the screenshot to OUT.png (default out/live-screenshot.png),
# showing PRESET (default light_kinds/spot; wgpuLighting.presets lists them).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash ci/setup.sh >/dev/null

shot=${1:-out/live-screenshot.png}
preset=${2:-light_kinds/spot}
.venv/bin/wgpu-lighting live --out out/live
mkdir -p "$(dirname "$shot")"
.venv/bin/python - "$PWD/out/live/index.html" "$shot" "$preset" <<'PY'
import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

page_file, shot, preset = sys.argv[1:4]
with sync_playwright() as playwright:
    browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=["--no-sandbox", "--enable-unsafe-webgpu"])
    page = browser.new_page(viewport={"width": 1024, "height": 768})
    page.goto(Path(page_file).as_uri())
    page.evaluate("window.wgpuLighting.ready")
    page.evaluate("(p) => wgpuLighting.showPreset(p)", preset)
    page.wait_for_timeout(300)
    page.screenshot(path=shot)
    browser.close()
print(f"wrote {shot}")
PY

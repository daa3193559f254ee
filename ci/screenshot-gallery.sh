#!/usr/bin/env bash
# Render the lecture gallery and take a headless-browser screenshot of its page, to look at it
# as a lecturer opens it from disk. Installs Debian's chromium when it is missing.
#
#   ci/screenshot-gallery.sh [OUT.png] [extra `wgpu-lighting gallery` arguments...]
#
# Writes the gallery into out/gallery (or --out DIR) and the screenshot to OUT.png
# (default out/gallery-screenshot.png). Exit status: the gallery's (1 if a figure fails),
# after the screenshot has been taken, so a failing gallery can still be looked at.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash ci/setup.sh

shot=${1:-out/gallery-screenshot.png}
[ $# -gt 0 ] && shift
out=out/gallery
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
    [ "${args[$i]}" = "--out" ] && out=${args[$((i + 1))]}
done

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
    echo "ci/screenshot-gallery.sh: installing chromium"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq chromium >/dev/null
    browser=$(command -v chromium)
fi

status=0
.venv/bin/wgpu-lighting gallery --out "$out" --no-progress "${args[@]}" || status=$?
[ -f "$out/index.html" ] || { echo "ci/screenshot-gallery.sh: no $out/index.html" >&2; exit 2; }

mkdir -p "$(dirname "$shot")"
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
page="file://$(cd "$out" && pwd)/index.html"
"$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
    --disable-component-update --disable-sync --user-data-dir="$profile" \
    --screenshot="$(realpath -m "$shot")" --window-size=1400,3000 "$page" 2>/dev/null
echo "ci/screenshot-gallery.sh: wrote $shot from $page"
exit "$status"

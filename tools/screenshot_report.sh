#!/usr/bin/env bash
# Render a report's index.html with headless Chromium (Debian package `chromium`) to a PNG screenshot.
# Usage: tools/screenshot_report.sh REPORT_DIR/index.html OUT.png [WIDTH] [HEIGHT]
set -euo pipefail
page=$(realpath "$1")
out=$(realpath -m "$2")
width=${3:-1400}
height=${4:-2000}
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
  echo "screenshot_report: chromium is not installed; install it with: apt-get install -y chromium" >&2
  exit 1
fi
"$browser" --headless --no-sandbox --disable-gpu --disable-background-networking \
  --disable-component-update --disable-sync --no-first-run --hide-scrollbars \
  --window-size="${width},${height}" --screenshot="$out" "file://$page" 2>/dev/null
test -s "$out" && echo "$out"

#!/usr/bin/env bash
# Re-make docs/screenshot.png: the window on the bundled model at 1000x600, the grid (G) and
# the axes gizmo (X) on, saved by the window's own screenshot key (P: the frame without the
# messages). Needs xvfb-run and xdotool; run it from the clone with orbitview installed:
#   bash docs/make_screenshot.sh
set -euo pipefail
cd "$(dirname "$0")/.."
shots=$(mktemp -d)
xvfb-run -a -s "-screen 0 1280x900x24" bash -s "$shots" <<'SCRIPT'
set -euo pipefail
shots=$1
orbitview --size 1000x600 --screenshot-dir "$shots" >/dev/null &
pid=$!
for _ in $(seq 1 300); do  # the window, its model loaded (the title drops "loading")
  window=$(xdotool search --pid "$pid" --name fandisk 2>/dev/null | head -1 || true)
  if [ -n "$window" ] && ! xdotool getwindowname "$window" | grep -q '^loading'; then break; fi
  sleep 0.2
done
xdotool windowfocus "$window"
xdotool mousemove --window "$window" 5 5
xdotool key --delay 200 g x p
for _ in $(seq 1 100); do ls "$shots"/*.png >/dev/null 2>&1 && break; sleep 0.2; done
xdotool key q
wait "$pid"
SCRIPT
cp "$shots"/*.png docs/screenshot.png
rm -r "$shots"
echo "wrote docs/screenshot.png"

#!/usr/bin/env bash
# The picture of the rerun viewer in docs/rerun.md (docs/viewer_helix.png): the pinned
# viewer (rerun-sdk in .venv) opens an NMPC helix recording headless and saves a screenshot.
#
#   make demo                          # writes demo/helix.rrd
#   examples/viewer_screenshot.sh [recording.rrd] [out.png]
#
# Needs xvfb-run and a software Vulkan driver (Debian: apt-get install xvfb
# mesa-vulkan-drivers).
set -euo pipefail
cd "$(dirname "$0")/.."
rrd="${1:-demo/helix.rrd}"
out="${2:-docs/viewer_helix.png}"
rerun="${RERUN:-.venv/bin/rerun}"
RERUN_ANALYTICS=false xvfb-run -a "$rerun" "$rrd" --screenshot-to "$out" --window-size 1600x1000
echo "wrote $out"

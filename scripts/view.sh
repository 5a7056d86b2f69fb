#!/usr/bin/env bash
# The main job: animate a clip with the shipped model and face and show it in the viewer.
# Installs missing Debian packages first. Without a display it renders an MP4 next to the clip instead.
#   bash scripts/view.sh CLIP.wav [gdp-viewer options...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
clip="${1:?usage: scripts/view.sh CLIP.wav [gdp-viewer options]}"
shift
bash "$root/scripts/install-system-packages.sh"
export NODEVICE_SELECT=1
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  exec cargo run --manifest-path "$root/Cargo.toml" --release -p gdp-viewer -- "$clip" "$@"
fi
out="${clip%.*}.gdp.mp4"
echo "no display: rendering $out instead (for a window: xvfb-run, or run this on a desktop)" >&2
exec cargo run --manifest-path "$root/Cargo.toml" --release -p gdp-viewer -- "$clip" --video "$out" "$@"

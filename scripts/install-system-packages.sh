#!/usr/bin/env bash
# Installs the Debian packages the build, the tests and the viewer need (skips what is present).
set -euo pipefail
packages=(
  pkg-config libasound2-dev                                   # audio playback (rodio/cpal → ALSA)
  mesa-vulkan-drivers libvulkan1 libgl1-mesa-dri libegl1 libegl-mesa0  # lavapipe software Vulkan
  xvfb xauth                                                  # windows without a display
  python3-venv                                                # the training venv
  flite espeak-ng festival festvox-us-slt-hts festvox-kallpc16k  # TTS voices: corpus, babble noise
  ffmpeg                                                      # --video (optional for the viewer); the trainer reads FLAC with it
  blender python3-numpy                                       # tests import our glTF files in Blender (headless)
  pocketsphinx-testdata                                       # real recordings (BSD) for the training corpus, tested
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# node + npm run the Khronos glTF validator in the tests (any node >= 18; keep one that is installed).
command -v npm >/dev/null 2>&1 || missing+=(nodejs npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}" >&2
  sudo_cmd=""; [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

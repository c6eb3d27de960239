#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs every Debian 12 package that building, running and testing Parachute needs.
# Idempotent: packages already present are left alone; nothing is downloaded outside apt.
# --plots also installs matplotlib for calib_sim/app/scripts/plot_sweep.py (the sweep's figures; not needed to
# build, run or test).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libopencv-dev libeigen3-dev libhdf5-dev hdf5-tools libgsl-dev libtiff-dev
  liblcm-dev liblcm-bin liblcm-java default-jdk-headless
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libreaderwriterqueue-dev libboost-dev
  libaravis-dev aravis-tools libusb-1.0-0-dev libxml2-dev
  libopenmpi-dev openmpi-bin
  ffmpeg
  python3
)
for arg in "$@"; do
  case "$arg" in
    --plots) packages+=(python3-matplotlib python3-numpy) ;;
    *) echo "install-deps: unknown option '$arg' (known: --plots)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"

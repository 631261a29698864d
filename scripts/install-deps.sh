#!/usr/bin/env bash
# Installs the Debian 12 packages usvs needs; skips the step when all are present.
set -euo pipefail
pkgs=(build-essential cmake pkg-config ccache
      libeigen3-dev libcgal-dev libtbb-dev libpcl-dev libvtk9-dev zlib1g-dev libassimp-dev libopencv-dev
      libinsighttoolkit5-dev
      libgtest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev libboost-dev
      pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
      clang-14 libclang-rt-14-dev libfuzzer-14-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages present" >&2
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=""
[ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
$sudo_cmd apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -q --no-install-recommends "${missing[@]}"

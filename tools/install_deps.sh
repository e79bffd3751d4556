#!/usr/bin/env bash
# Installs the Debian packages the project builds, tests and trains with (apt-get only; no PyPI).
# Skips apt entirely when everything is already installed. Needs root or sudo otherwise.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libxsimd-dev libopencv-imgcodecs-dev doctest-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev
  python3-torch python3-numpy python3-matplotlib python3-pytest
  qemu-user clang libclang-rt-14-dev
  crossbuild-essential-arm64
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages already installed"
  exit 0
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "install_deps: installing ${missing[*]}"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"

#!/usr/bin/env bash
# Installs the Debian 12 packages xiray needs. Idempotent: when every package is
# already installed it does nothing; otherwise it runs `apt-get update` once and
# installs the missing packages by name.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libflann-dev liblz4-dev libhdf5-dev zlib1g-dev
  libvulkan-dev mesa-vulkan-drivers glslang-tools vulkan-tools vulkan-validationlayers
  catch2 libpng-dev libcli11-dev nlohmann-json3-dev libtinyxml2-dev
  libglfw3-dev libimgui-dev xvfb xauth
  openmpi-bin libopenmpi-dev libhdf5-openmpi-dev
)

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

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

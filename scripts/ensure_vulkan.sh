#!/usr/bin/env bash
# Make sure a Vulkan loader and a driver (Mesa's lavapipe at least) are installed.
# As root on Debian/Ubuntu it installs them; otherwise it prints the exact command.
set -eu
have_loader() {
  # No pipe into grep -q: under pipefail an early exit of grep fails the pipeline.
  local libs
  libs=$(ldconfig -p 2>/dev/null || true)
  [[ $libs == *libvulkan.so.1* ]]
}
have_driver() {
  compgen -G '/usr/share/vulkan/icd.d/*.json' >/dev/null ||
    compgen -G '/etc/vulkan/icd.d/*.json' >/dev/null
}
if have_loader && have_driver; then
  exit 0
fi
pkgs="libvulkan1 mesa-vulkan-drivers"
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "Vulkan loader or driver missing: installing $pkgs"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends $pkgs
else
  echo "Vulkan loader or driver missing. Install them with:" >&2
  echo "  sudo apt-get install -y $pkgs" >&2
  exit 1
fi

#!/usr/bin/env bash
# Make sure the tools that tests/test_viewer.py drives a real X window with are here:
# Xvfb (a display without a screen), xdotool (key presses, resizes), xwd from x11-apps
# (window capture), and the X11 client libraries the glfw wheel loads.
# As root on Debian/Ubuntu it installs them; otherwise it prints the exact command and
# returns 0: the viewer tests then skip with that reason and the rest of the suite runs.
set -eu
# ldconfig's list is read once: `ldconfig -p | grep -q` under pipefail fails whenever
# grep exits early and ldconfig gets SIGPIPE, i.e. exactly when the library is found.
libs=$(ldconfig -p 2>/dev/null || true)
missing=""
for tool in Xvfb xdotool xwd; do
  command -v "$tool" >/dev/null 2>&1 || missing="$missing $tool"
done
for lib in libX11.so.6 libXrandr.so.2 libXcursor.so.1 libXi.so.6; do
  grep -qF "$lib" <<<"$libs" || missing="$missing $lib"
done
if [ -z "$missing" ]; then
  exit 0
fi
pkgs="xvfb xdotool x11-apps libx11-6 libxrandr2 libxcursor1 libxi6"
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "missing for the viewer test:$missing: installing $pkgs"
  export DEBIAN_FRONTEND=noninteractive
  # Wait for another apt (e.g. ensure_vulkan.sh in a parallel make) instead of failing.
  apt-get -o DPkg::Lock::Timeout=300 update -qq
  apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends $pkgs
else
  echo "missing for the viewer test:$missing; tests/test_viewer.py will skip." >&2
  echo "Install them with:  sudo apt-get install -y $pkgs" >&2
fi

#!/usr/bin/env bash
# Make sure a Chromium is here for tests/integration/test_batch.py, which opens the
# batch gallery page in a real headless browser through Playwright (Playwright's own
# browser downloads need the internet; Debian's chromium package does not).
# As root on Debian/Ubuntu it installs it; otherwise it prints the exact command and
# returns 0: that test then skips with the reason and the rest of the suite runs.
set -eu
for b in chromium chromium-browser google-chrome; do
  if command -v "$b" >/dev/null 2>&1; then
    exit 0
  fi
done
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "no Chromium for the batch gallery test: installing chromium"
  export DEBIAN_FRONTEND=noninteractive
  # Wait for another apt (ensure_vulkan.sh, ensure_x11.sh in a parallel make).
  apt-get -o DPkg::Lock::Timeout=300 update -qq
  apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends chromium
else
  echo "no Chromium: tests/integration/test_batch.py's browser test will skip." >&2
  echo "Install it with:  sudo apt-get install -y chromium" >&2
fi

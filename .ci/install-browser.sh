#!/bin/sh
# Install the headless browser that tests/test_browser.py (pytest marker "browser") drives.
#
#   chromium          Debian's Chromium, at /usr/bin/chromium (WebGL through its bundled
#                     SwiftShader: no GPU and no X server needed)
#   fonts-liberation  a font, so pages with text render without fontconfig warnings
#
# Tested on Debian 12 (bookworm), chromium 156. Idempotent: does nothing if
# /usr/bin/chromium is already there. Run as root, or with sudo available.
set -eu

if [ -x /usr/bin/chromium ]; then
    echo "install-browser: $(/usr/bin/chromium --version 2>/dev/null || echo chromium) already installed"
    exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    SUDO="sudo"
fi

$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends \
    chromium fonts-liberation

/usr/bin/chromium --version

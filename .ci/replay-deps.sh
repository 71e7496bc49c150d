#!/usr/bin/env bash
# Installs what the HTML replay test (app/tests/replay_html.rs) needs: Debian's Chromium.
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
    echo "chromium already installed"
    exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq chromium >/dev/null
chromium --version

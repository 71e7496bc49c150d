#!/usr/bin/env bash
# Installs what the browser tests (app/tests/replay_html.rs, monitor_html.rs) need: Debian's Chromium.
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
    echo "chromium already installed"
    exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq chromium >/dev/null
chromium --version

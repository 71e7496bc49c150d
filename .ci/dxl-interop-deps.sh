#!/usr/bin/env bash
# Installs what the Dynamixel SDK interop test (tests/tests/dxl_interop.rs) needs: the
# official ROBOTIS DynamixelSDK for Python from PyPI (pure Python; pulls in pyserial).
# .ci/run calls this before `cargo test`; in CI a missing SDK fails the test.
set -euo pipefail
if python3 -c "import dynamixel_sdk" 2>/dev/null; then
    echo "dynamixel_sdk already installed"
    exit 0
fi
python3 -m pip install --quiet --disable-pip-version-check "dynamixel-sdk==4.1.0"
python3 -c "import dynamixel_sdk; print('dynamixel_sdk installed:', dynamixel_sdk.__file__)"

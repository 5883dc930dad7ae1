#!/usr/bin/env bash
# Runs every test (GoogleTest suites, CLI and client checks) on the Vulkan driver present,
# lavapipe on a machine without a GPU. Sets up and builds first (fast when already done).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
BUILD_DIR=${BUILD_DIR:-build}
bash scripts/setup.sh
start=$(date +%s)
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$(nproc)" "$@"
echo "[test] all tests in $(( $(date +%s) - start )) s" >&2

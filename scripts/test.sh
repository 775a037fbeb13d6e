#!/usr/bin/env bash
# Every test: installs the Python package with its test extras into the current Python, then
# runs the Rust tests and the Python tests. Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --upgrade pip
python3 -m pip install --quiet ".[test]"
cargo test --workspace
python3 -m pytest -p no:cacheprovider

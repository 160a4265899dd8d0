#!/usr/bin/env bash
# Every gate and every test of rps-rs: the README's test command and what .ci/run runs.
# Builds the extension once, as the abi3 wheel users install, and tests that wheel.
#   1. Rust: rustfmt, clippy (warnings are errors), the core's unit tests (no Python needed).
#   2. The wheel: maturin build --release, installed here with the test, lint and docs tools.
#   3. Python: ruff (lint and format), mypy over python/rps_rs, stubtest of _core.pyi
#      against the built extension.
#   4. The wheel in a fresh virtual environment with no cargo or rustc on PATH (scripts/wheel_smoke.sh).
#   5. The documentation site, warnings as errors.
#   6. pytest, last, so its closing line ends the log.
set -euo pipefail
cd "$(dirname "$0")/.."
step() { printf '\n== %s\n' "$*"; }

step "rust: fmt, clippy, unit tests"
cargo fmt --check
cargo clippy --all-targets --features python --quiet -- -D warnings
cargo test --quiet

step "wheel: build once (abi3), install with the test, lint and docs extras"
python -m pip install --quiet "maturin>=1.5,<2"
rm -rf dist
maturin build --release --out dist
wheel=$(ls dist/rps_rs-*-abi3-*.whl)
python -m pip uninstall --quiet --yes rps-rs 2>/dev/null || true
python -m pip install --quiet "${wheel}[test,lint,docs,sweep]"

step "python: ruff, mypy, stubtest"
ruff check python tests scripts benchmarks docs
ruff format --check python tests scripts benchmarks docs
python -m mypy python/rps_rs
python -m mypy.stubtest rps_rs._core

step "wheel without a Rust toolchain"
bash scripts/wheel_smoke.sh "$wheel"

step "docs (warnings are errors)"
python -m sphinx -W --keep-going -q -b html docs docs/_build/html

step "pytest"
python -m pytest -q tests

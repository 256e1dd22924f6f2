#!/usr/bin/env bash
# The whole test suite of compound-sitl: formatting, lints, unit and integration tests.
# Needs only the Rust toolchain; run from anywhere.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked

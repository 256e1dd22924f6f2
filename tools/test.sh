#!/usr/bin/env bash
# The whole test suite of compound-sitl: formatting, lints, unit and integration tests.
# Needs the Rust toolchain and Python 3 (the end-to-end tests install their pinned packages
# into a virtual environment under target/); run from anywhere.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked
# End-to-end: the real binary driven over UDP by pymavlink (tests/e2e), the target/debug binary
# that `cargo test` has just built for the integration tests (a separate `cargo build` would
# resolve other dependency features and build the heavy ones again). The Python environment
# is created under target/ on first use, with the pinned requirements.
venv=target/e2e-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/e2e/requirements.txt
# Four vehicles at a time (pytest-xdist): the tests wait on the vehicles' paced time far more
# than they compute (about one core's worth at two at a time, 62 s; 42 s at four, 53 s at
# six), then the tests marked `alone` on their own.
"$venv/bin/python" -m pytest -q -n 4 -m "not alone" tests/e2e
"$venv/bin/python" -m pytest -q -m alone tests/e2e

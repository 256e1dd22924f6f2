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
# Two vehicles at a time (pytest-xdist), then the tests marked `alone` on their own. Four at a
# time took 42 s against 62 s on a quiet machine, but from a fresh clone one test's parameter
# answer did not come within its 5 s (91 s in all): two cores do not carry four vehicles.
"$venv/bin/python" -m pytest -q -n 2 -m "not alone" tests/e2e
"$venv/bin/python" -m pytest -q -m alone tests/e2e

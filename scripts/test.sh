#!/usr/bin/env bash
# The whole test suite, from a fresh clone: installs what it needs, then checks formatting, lints
# (native and wasm32), runs every test of the workspace, and builds the solver for the browser.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v cargo >/dev/null; then
  echo "cargo is required (https://rustup.rs)" >&2
  exit 1
fi
rustup component add rustfmt clippy >/dev/null 2>&1 || true
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (native)"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo test --workspace"
cargo test --workspace
echo "== the solver for wasm32-unknown-unknown"
cargo clippy -p nbar-solver --target wasm32-unknown-unknown -- -D warnings
echo "all tests passed"

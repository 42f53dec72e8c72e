#!/usr/bin/env bash
# Builds the browser bundle of the sketcher and serves it on 127.0.0.1 (`--build-only`: just build).
# Installs what it needs when missing: the wasm32 target and wasm-bindgen-cli at exactly the
# wasm-bindgen version in Cargo.lock. The bundle (target/web/) is the page from assets/web/ with the
# wasm-bindgen output; its size is printed. `--bench-hooks` builds in the benchmark hook the
# end-to-end test times (`jansen_sweeps`), which the product leaves out.
set -euo pipefail
cd "$(dirname "$0")/.."

features=gui
build_only=false
for arg in "$@"; do
  case "$arg" in
    --build-only) build_only=true ;;
    --bench-hooks) features=gui,bench-hooks ;;
    *) echo "usage: scripts/web.sh [--build-only] [--bench-hooks]" >&2; exit 2 ;;
  esac
done

out=target/web
ver=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/"/, "", $3); print $3; exit }' Cargo.lock)
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi
if ! wasm-bindgen --version 2>/dev/null | grep -qF " $ver"; then
  echo "== installing wasm-bindgen-cli $ver"
  cargo install wasm-bindgen-cli --version "=$ver"
fi
echo "== building the WASM bundle (profile web)"
cargo build --profile web --target wasm32-unknown-unknown -p nbar-app --no-default-features --features "$features"
rm -rf "$out"
mkdir -p "$out"
# No `name` section (function names for stack traces: 1.7 MB, 0.48 MB gzipped) nor producers.
wasm-bindgen --target web --no-typescript --remove-name-section --remove-producers-section --out-dir "$out" --out-name nbar \
  target/wasm32-unknown-unknown/web/nbar_app.wasm
cp assets/web/index.html "$out/"
raw=$(stat -c %s "$out/nbar_bg.wasm")
gz=$(gzip -9 -c "$out/nbar_bg.wasm" | wc -c)
echo "nbar_bg.wasm: $raw bytes, $gz bytes gzipped"

if $build_only; then
  exit 0
fi
port="${PORT:-8080}"
echo "== serving the sketcher on http://127.0.0.1:$port/"
exec python3 -m http.server "$port" --bind 127.0.0.1 --directory "$out"

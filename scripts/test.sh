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

# Off-screen rendering on a machine without a GPU: Mesa's lavapipe (Vulkan on the CPU).
if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
  echo "== installing Mesa's lavapipe for off-screen rendering"
  if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq mesa-vulkan-drivers libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null
fi
# GNU time measures the peak memory of a streamed recording (tests/safety.rs).
if [ ! -x /usr/bin/time ]; then
  if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq time >/dev/null
fi
# Mesa warns when XDG_RUNTIME_DIR is unset or invalid; give it a private one.
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR:-}" ]; then
  export XDG_RUNTIME_DIR="$(mktemp -d)"
  chmod 700 "$XDG_RUNTIME_DIR"
fi

# One build of each target, no incremental caches beside it: a fresh clone's build stays small on
# disk (set CARGO_INCREMENTAL=1 to keep them between runs of this script).
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (native)"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo doc (warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
echo "== cargo test --workspace"
cargo test --workspace
echo "== MCAP recordings read back by the official Python and TypeScript readers"
python3 -c "import mcap, mcap_protobuf, jsonschema, zstandard" 2>/dev/null ||
  python3 -m pip install --quiet mcap==1.6.0 mcap-protobuf-support==0.6.0 protobuf==7.37.1 jsonschema zstandard==0.25.0
python3 -c "import ezdxf" 2>/dev/null || python3 -m pip install --quiet ezdxf==1.4.5
if [ ! -d scripts/mcap-check/node_modules/@mcap/support ] || [ ! -d scripts/mcap-check/node_modules/@foxglove/ws-protocol ]; then
  (cd scripts/mcap-check && npm install --no-audit --no-fund --silent)
fi
rec=$(mktemp -d)
trap 'rm -rf "$rec"' EXIT
nbar=target/debug/nbar
# Protobuf recordings (the default), each with the CSV of the same run beside it: both readers
# compare every state message with its row, to the last bit.
$nbar simulate assets/examples/jansen.json --steps 360 --mcap "$rec/jansen.mcap" --csv "$rec/jansen.csv" 2>/dev/null
$nbar simulate assets/examples/quick-return.json --steps 100 --ground rocker --mcap "$rec/quick-return.mcap" --csv "$rec/quick-return.csv" 2>/dev/null
$nbar simulate assets/examples/triple-rocker.json --steps 500 --on-limit reverse --mcap "$rec/triple-rocker.mcap" --csv "$rec/triple-rocker.csv" 2>/dev/null
$nbar simulate assets/examples/fourbar-loops.json --sweep 0:90 --steps 90 --mcap "$rec/sweep.mcap" --csv "$rec/sweep.csv" 2>/dev/null
$nbar simulate assets/examples/jansen.json --steps 100 --mcap "$rec/uncompressed.mcap" --mcap-uncompressed 2>/dev/null
# With every instant centre (the slider's at infinity) in the state messages and their schema.
$nbar simulate assets/examples/slider-crank.json --steps 100 --centres --mcap "$rec/centres.mcap" --csv "$rec/centres.csv" 2>/dev/null
# With the forces in the state messages and as arrows in the scene.
$nbar simulate assets/examples/fourbar-weight.json --steps 100 --forces --mcap "$rec/forces.mcap" --csv "$rec/forces.csv" 2>/dev/null
# Streamed to standard output (a pipe cannot seek).
$nbar simulate assets/examples/jansen.json --steps 360 --mcap - 2>/dev/null | cat > "$rec/streamed.mcap"
# JSON messages with JSON Schemas, as asked for, with centres and forces.
$nbar simulate assets/examples/jansen.json --steps 100 --mcap "$rec/json.mcap" --mcap-encoding json 2>/dev/null
$nbar simulate assets/examples/fourbar-weight.json --steps 100 --forces --centres --mcap "$rec/json-forces.mcap" --mcap-encoding json 2>/dev/null
# Chunks are zstd-compressed unless --mcap-uncompressed: each reader checks which.
mcaps=$(for f in "$rec"/*.mcap; do case $f in *uncompressed*) echo "$f:none" ;; *) echo "$f:zstd" ;; esac; done)
python3 scripts/mcap-check/validate.py $mcaps
node scripts/mcap-check/validate.mjs $mcaps
pairs=$(for f in "$rec"/*.csv; do echo "${f%.csv}.mcap $f"; done)
python3 scripts/mcap-check/against_csv.py $pairs
# The picture in docs/OUTPUT.md, drawn from a recording by the official reader alone.
python3 -c "import matplotlib" 2>/dev/null || python3 -m pip install --quiet matplotlib==3.11.2
python3 scripts/mcap-check/picture.py "$rec/jansen.mcap" H "$rec/mcap-scene.png"
echo "== The live view read by Foxglove's own protocol client (@foxglove/ws-protocol) at 1 000 steps/s"
$nbar simulate assets/examples/jansen.json --steps 2000 --dt 0.001 --live 127.0.0.1:0 --csv "$rec/live.csv" 2>"$rec/live.err" &
live=$!
for _ in $(seq 200); do grep -q "ws://" "$rec/live.err" 2>/dev/null && break; sleep 0.05; done
addr=$(grep -o "ws://[0-9.:]*" "$rec/live.err" | head -1 | cut -c6-)
node scripts/mcap-check/live.mjs "$addr" "$rec/live.csv"
wait $live
echo "== CSV read by Python's csv module (no comment lines unless --csv-metadata)"
$nbar simulate assets/examples/fourbar-weight.json --steps 90 --forces --centres --csv "$rec/plain.csv" 2>/dev/null
python3 - "$rec/plain.csv" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1], newline="")))
assert rows[0][:2] == ["step", "t"], rows[0][:4]
assert len(rows) == 92 and all(len(r) == len(rows[0]) for r in rows), "ragged CSV"
float(rows[1][1])
print("CSV:", len(rows) - 1, "rows of", len(rows[0]), "columns read by the csv module")
PY
echo "== SVG drawings parse as XML"
$nbar render assets/examples/jansen.json --svg "$rec/jansen.svg" --trace H --contour v --gradient
$nbar render assets/examples/watt2-sixbar.json --svg "$rec/watt.svg" --ground L4 --contour a --map turbo --theme dark
$nbar render assets/examples/fourbar-crank-rocker.json --svg "$rec/four-bar.svg" --all-configurations --arrows --png "$rec/four-bar.png"
python3 -c "import sys, xml.dom.minidom; [xml.dom.minidom.parse(f) for f in sys.argv[1:]]; print(len(sys.argv) - 1, 'SVG files parse')" "$rec"/*.svg
echo "== a GIF of Jansen's leg (decoded back by the gif crate in tests/exports.rs too) and DXF drawings read back by ezdxf"
$nbar render assets/examples/jansen.json --gif "$rec/jansen.gif" --fps 10 --size 320x240 --trace H --contour v
test "$(head -c 6 "$rec/jansen.gif")" = GIF89a
$nbar render assets/examples/fourbar-crank-rocker.json --dxf "$rec/four-bar.dxf" --trace B
$nbar render assets/examples/slider-crank.json --dxf "$rec/slider-crank.dxf"
$nbar render assets/examples/stephenson3-sixbar.json --dxf "$rec/stephenson3.dxf" --trace C
python3 scripts/dxf-check/validate.py "$rec/four-bar.dxf:holes=4,pivots=2,blocks=0,traces=1" \
  "$rec/slider-crank.dxf:holes=3,blocks=1,traces=0" "$rec/stephenson3.dxf:holes=7,pivots=3,traces=1"
echo "== the user guide's pictures, drawn afresh by nbar and compared with docs/guide/"
scripts/guide.sh
echo "== the batch commands without the sketcher: neither eframe nor rfd linked"
if cargo tree -q -p nbar --no-default-features -e normal | grep -E " (eframe|egui|egui-winit|rfd|winit) v"; then
  echo "a build without the gui feature still depends on the crates above"; exit 1
fi
cargo clippy -p nbar --no-default-features -- -D warnings
echo "== the Python package: built from this checkout, its tests (pytest; Dask on a LocalCluster) and examples"
python3 -m pip install --quiet --disable-pip-version-check numpy==2.4.6 pytest==9.2.0 pandas==3.1.1 \
  matplotlib==3.11.2 dask==2026.8.0 distributed==2026.8.0
python3 -m pip install --quiet --disable-pip-version-check ./python
NBAR_BIN=target/debug/nbar MPLBACKEND=Agg python3 -m pytest -q -p no:cacheprovider python/tests
for example in examples/python/*.py; do
  MPLBACKEND=Agg python3 "$example" >/dev/null
done
echo "== the solver and the sketcher for wasm32-unknown-unknown"
cargo clippy -p nbar-solver --target wasm32-unknown-unknown -- -D warnings
cargo clippy -p nbar-app --no-default-features --features gui,bench-hooks --target wasm32-unknown-unknown -- -D warnings
echo "== the sketcher in the browser: bundle, then headless Chromium end to end (WebGL2 and WebGPU)"
if ! command -v chromium >/dev/null; then
  echo "== installing Debian's chromium"
  if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq chromium >/dev/null
fi
scripts/web.sh --build-only --bench-hooks
if [ ! -d scripts/web-e2e/node_modules/playwright-core ]; then
  (cd scripts/web-e2e && npm install --no-audit --no-fund --silent)
fi
node scripts/web-e2e/e2e.mjs target/web
echo "== the design report in the browser (sections, pictures, motion, a golden of its top)"
cargo run -q -- report assets/examples/jansen-gravity.json --html target/report-jansen-gravity.html --force
node scripts/web-e2e/report.mjs target/report-jansen-gravity.html
echo "all tests passed"

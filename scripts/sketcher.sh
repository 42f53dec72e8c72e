#!/usr/bin/env bash
# Opens the sketcher (`cargo run --release`) on a fresh machine: installs the window-system and
# Vulkan libraries it needs when they are missing (Mesa's lavapipe stands in for a GPU), then runs
# it. Extra arguments go to nbar, e.g. `scripts/sketcher.sh gui assets/examples/jansen.json`.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v cargo >/dev/null; then
  echo "cargo is required (https://rustup.rs)" >&2
  exit 1
fi
if command -v apt-get >/dev/null; then
  need=()
  ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1 || need+=(mesa-vulkan-drivers)
  ldconfig -p | grep -q libxkbcommon-x11.so || need+=(libxkbcommon-x11-0)
  ldconfig -p | grep -q libEGL.so || need+=(libegl1)
  if [ ${#need[@]} -gt 0 ]; then
    echo "== installing ${need[*]}"
    if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}" >/dev/null
  fi
fi
exec cargo run --release -- "$@"

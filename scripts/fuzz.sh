#!/usr/bin/env bash
# Runs each fuzz target for a bounded time (default 60 s each; FUZZ_SECONDS to change), with the
# corpus under fuzz/corpus/<target> seeded from the shipped examples. Crash reproducers land in
# fuzz/artifacts/<target>; turn each into a regression test. Not part of the default test command.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz
rustup toolchain list | grep -q nightly || rustup toolchain install nightly --profile minimal
for target in parse solve convert; do
  mkdir -p "fuzz/corpus/$target"
  cp -n assets/examples/*.json "fuzz/corpus/$target/" 2>/dev/null || true
  cp -n tests/bad-inputs/*.json "fuzz/corpus/$target/" 2>/dev/null || true
  echo "== $target for ${seconds}s"
  cargo +nightly fuzz run "$target" "fuzz/corpus/$target" -- -max_total_time="$seconds" -max_len=65536 -timeout=10 2>&1 \
    | grep -E "^(#[0-9]+ *DONE|Done|==[0-9]+== ERROR|SUMMARY|artifact_prefix|Test unit written)" || true
done

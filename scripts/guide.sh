#!/usr/bin/env bash
# The user guide's pictures (docs/guide/*.svg), drawn by nbar itself from the shipped examples:
# `scripts/guide.sh` draws them afresh and fails when a committed one differs (the test command
# runs it, so the guide's pictures never go stale); `scripts/guide.sh --update` rewrites them. The
# guide's other pictures are the sketcher's and the report's goldens, which their own tests keep.
# It also checks that the commands the guide shows still say what it quotes.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q --bin nbar
nbar=target/debug/nbar
update=0
[ "${1:-}" = "--update" ] && update=1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

draw() {
  local name=$1
  shift
  "$nbar" render "$@" --svg "$out/$name.svg"
}
draw four-bar assets/examples/fourbar-crank-rocker.json --dimensions --link-labels --trace B --scale-bar
draw contour assets/examples/watt2-sixbar.json --contour omega --per-link
draw configurations assets/examples/fourbar-crank-rocker.json --all-configurations
draw inversion assets/examples/watt2-sixbar.json --ground L4 --trace D
draw stephenson assets/examples/stephenson3-sixbar.json --trace B --trace D
draw arm assets/examples/arm-2r-line.json --trace E
draw forces assets/examples/fourbar-weight.json --forces
draw straight-line docs/guide/straight-line.json --trace C
draw jansen-foot assets/examples/jansen.json --trace H --centres
draw bands assets/examples/jansen.json --trace H --trace G --tolerance 0.05

status=0
for f in "$out"/*.svg; do
  name=$(basename "$f")
  if [ "$update" = 1 ]; then
    cp "$f" "docs/guide/$name"
  elif ! cmp -s "$f" "docs/guide/$name"; then
    echo "docs/guide/$name is stale: run scripts/guide.sh --update" >&2
    status=1
  fi
done

# What the guide quotes of the commands' answers.
says() {
  local text=$1
  shift
  if ! "$nbar" "$@" 2>&1 | grep -qF -- "$text"; then
    echo "guide: \`nbar $*\` no longer says \"$text\"" >&2
    status=1
  fi
}
says "four-bar loop 1: crank-rocker (ground 6.0000000000, input 2.0000000000, coupler 7.0000000000, output 9.0000000000); transmission angle at the start 25.208765°" check assets/examples/fourbar-crank-rocker.json
says "loops 1, 2 together" check assets/examples/stephenson3-sixbar.json
says "34 pairs checked: 34 keep clear, 0 touch" check assets/examples/jansen.json --interference
says "layers under which nothing touches" check assets/examples/stephenson3-sixbar.json --interference
says "most sensitive to" check assets/examples/fourbar-crank-rocker.json --tolerance 0.05
# The straight-line design is the search's own (seed 1), its coupler point on the six targets.
"$nbar" synthesize assets/synthesis/straight-line.json --out "$out/synthesis" --candidates 1 >/dev/null 2>&1
python3 - "$out/synthesis/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
best = s["candidates"][0]
assert best["check"]["passed"] and best["max_error"] < 1e-9, best["max_error"]
PY
[ "$status" = 0 ] && echo "the guide's pictures are current"
exit $status

#!/usr/bin/env bash
# A viewer we did not write opens a ferrobot recording: the Rerun web viewer (npm
# @rerun-io/web-viewer, with its own MCAP importer compiled to WebAssembly) in headless Chromium
# loads a pick-and-place recorded by `ferrobot task run --record`; fails on any import error.
# Builds nothing: expects FERROBOT_BIN or target/{release,debug}/ferrobot; Debian's chromium.
# The screenshot goes to OUT (default: a temporary file; docs/recording-rerun.png is one).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../../.." && pwd)"
bin="${FERROBOT_BIN:-}"
for candidate in "$root/target/release/ferrobot" "$root/target/debug/ferrobot"; do
  [[ -z "$bin" && -x "$candidate" ]] && bin="$candidate"
done
[[ -n "$bin" && -x "$bin" ]] || { echo "run.sh: no ferrobot binary (set FERROBOT_BIN)" >&2; exit 2; }
[[ -d "$here/node_modules/@rerun-io/web-viewer" ]] || (cd "$here" && npm ci --no-audit --no-fund)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" task run "pick up the blue cube and bring it to the dock" --record "$work/pick.mcap" --json >/dev/null
node "$here/shot.mjs" "$work/pick.mcap" "${OUT:-$work/shot.png}" "${WAIT:-20}"

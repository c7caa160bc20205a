#!/usr/bin/env bash
# Browser test of the dashboard against a real `ferrobot serve` (CI calls this).
#
# Builds nothing: expects target/release/ferrobot or target/debug/ferrobot (or FERROBOT_BIN).
# Needs node >= 20 and Debian's chromium (/usr/bin/chromium, or CHROMIUM_PATH).
# Runs `npm ci` here if node_modules is absent, starts the server on a free loopback port with a
# throwaway SQLite database, runs e2e.mjs, voice.mjs (push-to-talk with a WAV as the microphone,
# the spoken reply, an open palm's e-stop) and planner.mjs (the AI System Planner page, its
# screenshot in FERROBOT_PLANNER_SCREENSHOT, default docs/planner.png), stops the server; then
# starts `serve --world bookshelf` (the 3-D arm world) and runs arm.mjs (the 3-D view, a pick's
# motion frames; its screenshot in FERROBOT_ARM_SCREENSHOT, default docs/dashboard-arm.png); then
# `serve --fleet 2` (two robot processes) on the same port, runs fleet.mjs, and exits with the
# tests' status.
# The screenshot goes to FERROBOT_SCREENSHOT (default docs/dashboard.png under the repo root).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"

bin="${FERROBOT_BIN:-}"
if [[ -z "$bin" ]]; then
  for candidate in "$root/target/release/ferrobot" "$root/target/debug/ferrobot"; do
    if [[ -x "$candidate" ]]; then bin="$candidate"; break; fi
  done
fi
if [[ -z "$bin" || ! -x "$bin" ]]; then
  echo "run.sh: no ferrobot binary: build it first (cargo build --release -p ferrobot) or set FERROBOT_BIN" >&2
  exit 2
fi
command -v node >/dev/null || { echo "run.sh: node (>= 20) is not installed" >&2; exit 2; }

if [[ ! -d "$here/node_modules/playwright-core" ]]; then
  # playwright-core never downloads browsers; this only fetches the pinned npm package.
  (cd "$here" && npm ci --no-audit --no-fund)
fi

tmp="$(mktemp -d "${TMPDIR:-/tmp}/ferrobot-browser.XXXXXX")"
port="${FERROBOT_PORT:-$(node -e 'const s=require("net").createServer();s.listen(0,"127.0.0.1",()=>{console.log(s.address().port);s.close()})')}"
token="${FERROBOT_TOKEN:-TESTTOKEN}"
url="http://127.0.0.1:$port"

server_pid=""
cleanup() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill "$server_pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$server_pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT

echo "run.sh: starting $bin serve on $url" >&2
"$bin" serve --addr "127.0.0.1:$port" --db "sqlite://$tmp/ferrobot.db?mode=rwc" --token "$token" --speed 20 \
  >"$tmp/server.log" 2>&1 &
server_pid=$!

ready=""
for _ in $(seq 300); do
  if ! kill -0 "$server_pid" 2>/dev/null; then break; fi
  if node -e 'fetch(process.argv[1]).then(r=>process.exit(r.ok?0:1),()=>process.exit(1))' "$url/api/v1/health"; then
    ready=1; break
  fi
  sleep 0.2
done
if [[ -z "$ready" ]]; then
  echo "run.sh: the server did not become healthy at $url/api/v1/health; its log:" >&2
  cat "$tmp/server.log" >&2
  exit 1
fi

status=0
FERROBOT_URL="$url" FERROBOT_TOKEN="$token" node "$here/e2e.mjs" || status=$?
if [[ "$status" -ne 0 ]]; then
  echo "run.sh: browser test failed (exit $status); last lines of the server log:" >&2
  tail -n 60 "$tmp/server.log" >&2
  exit "$status"
fi
# The AI System Planner on the same server: draft in localStorage, exports, Run.
FERROBOT_URL="$url" FERROBOT_TOKEN="$token" node "$here/planner.mjs" || status=$?
if [[ "$status" -ne 0 ]]; then
  echo "run.sh: planner browser test failed (exit $status); last lines of the server log:" >&2
  tail -n 60 "$tmp/server.log" >&2
  exit "$status"
fi

# Voice and gestures on the same server: the microphone is a WAV of espeak-ng saying the command.
if "$bin" voice say "go to the kitchen" --out "$tmp/command.wav" 2>"$tmp/say.log"; then
  FERROBOT_URL="$url" FERROBOT_TOKEN="$token" FERROBOT_SPEECH_WAV="$tmp/command.wav" node "$here/voice.mjs" || status=$?
  if [[ "$status" -ne 0 ]]; then
    echo "run.sh: voice browser test failed (exit $status); last lines of the server log:" >&2
    tail -n 60 "$tmp/server.log" >&2
    exit "$status"
  fi
elif [[ "${FERROBOT_REQUIRE_VOICE:-}" == "1" ]]; then
  echo "run.sh: FERROBOT_REQUIRE_VOICE=1 but espeak-ng could not speak: $(cat "$tmp/say.log")" >&2
  exit 1
else
  echo "run.sh: voice test skipped: $(cat "$tmp/say.log")" >&2
fi

# Stops the server and starts `serve NAME-ARGS…` on the same port (its log in $tmp/NAME.log),
# waits until it answers, then runs NAME.mjs against it; a failure shows the log's end and exits.
rerun_with() {
  local name="$1"
  shift
  kill "$server_pid" 2>/dev/null || true
  wait "$server_pid" 2>/dev/null || true
  echo "run.sh: starting $bin serve $* on $url" >&2
  "$bin" serve "$@" --addr "127.0.0.1:$port" --db "sqlite://$tmp/$name.db?mode=rwc" --token "$token" \
    >"$tmp/$name.log" 2>&1 &
  server_pid=$!
  for _ in $(seq 300); do
    if node -e 'fetch(process.argv[1]).then(r=>process.exit(r.ok?0:1),()=>process.exit(1))' "$url/api/v1/health"; then break; fi
    sleep 0.2
  done
  FERROBOT_URL="$url" FERROBOT_TOKEN="$token" node "$here/$name.mjs" || status=$?
  if [[ "$status" -ne 0 ]]; then
    echo "run.sh: $name browser test failed (exit $status); last lines of the server log:" >&2
    tail -n 60 "$tmp/$name.log" >&2
    exit "$status"
  fi
}

# The dashboard on the 3-D arm world: the view in WebGL (SwiftShader), a pick's motion frames.
rerun_with arm --world bookshelf --speed 4
# The dashboard on a fleet: two robot processes and a world process behind the same page.
rerun_with fleet --fleet 2
exit "$status"

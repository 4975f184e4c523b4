#!/bin/sh
# Browser tests of web/dist (build it first: sh web/build.sh): the CLI writes the expected files
# into target/web/cli/, a static server serves web/dist, and web/test.mjs drives headless
# Chromium (the system's, through playwright-core from npm). Screenshots and the measured
# figures (target/web/metrics.json) are written under target/web/.
set -eu
cd "$(dirname "$0")/.."
[ -f web/dist/index.html ] || { echo "web/test.sh: web/dist is missing: run sh web/build.sh first" >&2; exit 2; }
chromium=${CHROMIUM:-$(command -v chromium || true)}
[ -n "$chromium" ] || { echo "web/test.sh: chromium is missing (apt-get install -y chromium)" >&2; exit 2; }
[ -d web/node_modules/playwright-core ] || (cd web && npm ci --no-audit --no-fund)
cargo build --release --bin omniform
cli=target/release/omniform
mkdir -p target/web/cli
rm -f target/web/*.png
$cli optimize formations/rectangle-2x3.json --out target/web/cli/rectangle-2x3.result.json \
  --ros-params target/web/cli/rectangle-2x3.ros.yaml 2>/dev/null
for format in mjcf urdf; do
  $cli export target/web/cli/rectangle-2x3.result.json --format $format \
    --out target/web/cli/rectangle-2x3.$format 2>/dev/null
done
$cli optimize formations/hexagon-cage.json --energy-check none --out target/web/cli/hexagon-cage.result.json 2>/dev/null
$cli optimize formations/triangle.json --energy-check none --out target/web/cli/triangle.result.json 2>/dev/null
$cli optimize formations/grid-3x4.json --energy-check none --out target/web/cli/grid-3x4.result.json 2>/dev/null
$cli simulate target/web/cli/rectangle-2x3.result.json --trajectory circle --duration 20 \
  --out target/web/cli/rectangle-2x3.simulate.json 2>/dev/null
$cli sweep polyomino:n=3..4 ring:n=5 --starts 1 --out target/web/cli/sweep.csv 2>/dev/null
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
python3 -m http.server "$port" --bind 127.0.0.1 -d web/dist >target/web/server.log 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT INT TERM
# Wait for the server to answer (at most 10 s).
i=0
until python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:$port/')" 2>/dev/null; do
  i=$((i + 1)); [ $i -lt 100 ] || { echo "web/test.sh: the static server did not start" >&2; exit 1; }
  sleep 0.1
done
OMNIFORM_WEB_URL="http://127.0.0.1:$port/" CHROMIUM="$chromium" node web/test.mjs

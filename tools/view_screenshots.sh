#!/usr/bin/env bash
# Regenerates the screenshots of the book's "Look at your motion" page
# (book/src/figures/view/): the Solo12 trot solution, and experiment 1's DDP
# and Risk-Contact simulations at the unexpected impact, overlaid and side
# by side. Needs headless Chromium (`apt-get install chromium`, or
# CROCUS_CHROMIUM=/path/to/chrome).
set -euo pipefail
cd "$(dirname "$0")/.."
out=book/src/figures/view
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
crocus() { cargo run --release --quiet -- "$@"; }
browser=${CROCUS_CHROMIUM:-chromium}
shot() {
  "$browser" --headless --no-sandbox --disable-gpu --enable-unsafe-swiftshader --hide-scrollbars \
    --window-size=1200,800 --user-data-dir="$tmp/profile" --screenshot="$2" "file://$1" 2>/dev/null
  test -s "$2"
}

crocus solve problems/solo12/trot.yaml --out "$tmp/trot" --quiet > /dev/null
crocus view "$tmp/trot/solution.json" --out "$tmp/trot.html"
shot "$tmp/trot.html#t=0.45&zoom=1.2" "$out/trot.png"

crocus experiment problems/experiments/noise_models.yaml --out "$tmp/nm" --logs > /dev/null
crocus view "$tmp/nm/logs/ddp.json" "$tmp/nm/logs/risk-contact-ral2021-minus7.5.json" --out "$tmp/exp1.html"
shot "$tmp/exp1.html#t=0.505&log=1&zoom=1.4&az=-1.25" "$out/experiment1_overlay.png"
shot "$tmp/exp1.html#t=0.505&log=1&layout=side&zoom=1.3&az=-1.25" "$out/experiment1_side.png"
echo "wrote $out/trot.png, $out/experiment1_overlay.png, $out/experiment1_side.png"

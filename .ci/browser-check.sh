#!/usr/bin/env bash
# Renders an HTML report in headless Chromium (Debian's `chromium` package),
# fails on console errors or an empty page, and saves a screenshot.
#
#   .ci/browser-check.sh REPORT.html SCREENSHOT.png
#
# Installs chromium with apt-get if it is missing (CI runs as root).
# WINDOW_SIZE=W,H sets the screenshot size (default 1400,5000).
set -euo pipefail

if [ $# -ne 2 ]; then
    echo "usage: $0 REPORT.html SCREENSHOT.png" >&2
    exit 2
fi
report=$(realpath "$1")
shot=$(realpath -m "$2")
[ -f "$report" ] || { echo "browser-check: no such file: $report" >&2; exit 2; }

browser=""
for b in chromium chromium-browser; do
    if command -v "$b" >/dev/null 2>&1; then browser=$b; break; fi
done
if [ -z "$browser" ]; then
    echo "browser-check: installing chromium" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq chromium >/dev/null
    browser=chromium
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run
       --disable-background-networking --disable-component-update --disable-sync
       --hide-scrollbars --enable-logging=stderr --v=0)

# 1. The DOM after load, with the console on stderr.
"$browser" "${flags[@]}" --user-data-dir="$work/profile-dom" --dump-dom "file://$report" \
    >"$work/dom.html" 2>"$work/dom.log" || { cat "$work/dom.log" >&2; echo "browser-check: chromium failed" >&2; exit 1; }
# 2. The screenshot.
"$browser" "${flags[@]}" --user-data-dir="$work/profile-shot" --window-size=${WINDOW_SIZE:-1400,5000} \
    --screenshot="$shot" "file://$report" >"$work/shot.log" 2>&1 || { cat "$work/shot.log" >&2; echo "browser-check: chromium failed" >&2; exit 1; }

fail=0
# Chromium logs every console message as `INFO:CONSOLE:<line>] "text", source: ...`
# without its level. The report has no scripts, so any console message at all
# (a script error, a blocked resource) is an error and fails the check.
if grep -hE ':CONSOLE[:(]' "$work/dom.log" "$work/shot.log" >&2; then
    echo "browser-check: console errors" >&2
    fail=1
fi
# The page must have rendered: every section heading and at least one SVG figure.
for h in "Summary" "Arena" "Tubes over time" "Negotiation" "Obligations" "Side conditions" \
         "Falsification" "Checker settings" "Signature and re-verification"; do
    if ! grep -q "$h</h2>" "$work/dom.html"; then
        echo "browser-check: section '$h' missing in the rendered DOM" >&2
        fail=1
    fi
done
if ! grep -q "<svg" "$work/dom.html"; then
    echo "browser-check: no SVG figure in the rendered DOM" >&2
    fail=1
fi
if [ ! -s "$shot" ]; then
    echo "browser-check: no screenshot written" >&2
    fail=1
fi
[ "$fail" = 0 ] && echo "browser-check: $1 rendered without console errors; screenshot $2"
exit "$fail"

#!/usr/bin/env bash
# Checks auditor reports as a reader sees them (issue 28):
#   .ci/browser-check.sh --expect STANDING REPORT.html SCREENSHOT.png [HEIGHT]
#       headless Chromium (Debian's `chromium`, driven by playwright-core):
#       no console message, every section, exactly one verification banner
#       whose standing is STANDING, no overlapping text (bounding boxes),
#       nothing outside its figure, nothing wider than the page; saves a
#       screenshot of the top HEIGHT pixels (default 2400).
#   .ci/browser-check.sh --markdown STANDING SUMMARY.md [--base URL DIR] [--html URL REPORT.html]
#       the Markdown summary through a GFM renderer (markdown-it): the
#       banner, tables, and no broken image or link.
#
# Installs what it needs on a clean machine (CI runs as root): chromium
# with apt-get, node and npm with apt-get, and the pinned npm packages of
# .ci/browser/package-lock.json with `npm ci`.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

if [ $# -lt 3 ]; then
    echo "usage: $0 --expect STANDING REPORT.html SCREENSHOT.png [HEIGHT] | --markdown STANDING SUMMARY.md [...]" >&2
    exit 2
fi

apt_install() {
    export DEBIAN_FRONTEND=noninteractive
    [ -n "${APT_UPDATED:-}" ] || { apt-get update -qq >/dev/null; APT_UPDATED=1; }
    apt-get install -y -qq "$@" >/dev/null
}
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || { echo "browser-check: installing node and npm" >&2; apt_install nodejs npm; }
if [ ! -d "$here/browser/node_modules/playwright-core" ] || [ ! -d "$here/browser/node_modules/markdown-it" ]; then
    (cd "$here/browser" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi

case "$1" in
    --expect)
        [ $# -ge 4 ] || { echo "usage: $0 --expect STANDING REPORT.html SCREENSHOT.png [HEIGHT]" >&2; exit 2; }
        if [ -z "${CHROMIUM:-}" ]; then
            for b in chromium chromium-browser; do
                if command -v "$b" >/dev/null 2>&1; then CHROMIUM=$(command -v "$b"); break; fi
            done
        fi
        if [ -z "${CHROMIUM:-}" ]; then
            echo "browser-check: installing chromium" >&2
            apt_install chromium
            CHROMIUM=/usr/bin/chromium
        fi
        export CHROMIUM
        exec node "$here/browser/check.mjs" "$@"
        ;;
    --markdown)
        shift
        exec node "$here/browser/md-check.mjs" --expect "$@"
        ;;
    *)
        echo "usage: $0 --expect STANDING REPORT.html SCREENSHOT.png | --markdown STANDING SUMMARY.md" >&2
        exit 2
        ;;
esac

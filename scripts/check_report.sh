#!/bin/sh
# Loads an HTML report in headless Chromium (Debian `chromium`) and checks that the page
# rendered and every picture on it decoded. Usage: scripts/check_report.sh REPORT.html
set -eu
report=${1:?usage: check_report.sh REPORT.html}
[ -f "$report" ] || { echo "check_report: $report: no such file" >&2; exit 2; }
browser=$(command -v chromium || command -v chromium-browser || true)
[ -n "$browser" ] || { echo "check_report: chromium is not installed (apt-get install chromium)" >&2; exit 2; }
path=$(cd "$(dirname "$report")" && pwd)/$(basename "$report")
dom=$("$browser" --headless --no-sandbox --disable-gpu --virtual-time-budget=20000 \
  --dump-dom "file://$path" 2>/dev/null)
verdict=$(printf '%s' "$dom" | grep -o 'data-images="[^"]*"' | head -n 1 || true)
case "$verdict" in
  *" 0 missing\""*) echo "check_report: $report: ${verdict#data-images=}" ;;
  "") echo "check_report: $report: the page did not finish loading" >&2; exit 1 ;;
  *) echo "check_report: $report: ${verdict#data-images=}" >&2; exit 1 ;;
esac

#!/usr/bin/env bash
# Posts the paper scenario to a running `ecaso serve` and prints the result JSON.
#   examples/curl.sh [BASE_URL] [SCENARIO.json]
# BASE_URL defaults to $ECASO_URL, then http://127.0.0.1:8080. For the picture instead, add
#   -H 'Accept: image/png' -o paths.png
# and for both in one JSON document, post to "$base/v1/missions?include=image".
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
base="${1:-${ECASO_URL:-http://127.0.0.1:8080}}"
scenario="${2:-$here/paper-8uav.json}"

# --fail-with-body: a 4xx/5xx exits non-zero but still shows the problem document naming the field.
curl --silent --show-error --fail-with-body \
  --header 'Content-Type: application/json' \
  --data-binary "@$scenario" \
  "$base/v1/missions"

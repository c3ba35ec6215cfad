#!/usr/bin/env bash
# Writes recordings with every compression (bag_bench generate: all pipeline topics) and opens
# them with the MCAP libraries Foxglove and Lichtblick use, decoding every message from its
# omgidl schema (foxglove_check.js). Skipped (77) unless APO_MCAP_NODE_MODULES names a
# node_modules folder with @mcap/core, @mcap/nodejs, @mcap/support, @foxglove/omgidl-parser and
# @foxglove/omgidl-serialization, e.g. after
#   npm install --prefix /opt/apo-mcap @mcap/core @mcap/nodejs @mcap/support \
#       @foxglove/omgidl-parser @foxglove/omgidl-serialization
#   export APO_MCAP_NODE_MODULES=/opt/apo-mcap/node_modules
set -euo pipefail
bench=$1
bag=$2
modules=${APO_MCAP_NODE_MODULES:-}
if [[ -z "$modules" || ! -d "$modules/@mcap/core" ]] || ! command -v node >/dev/null; then
  echo "APO_MCAP_NODE_MODULES is not set to a node_modules folder with @mcap/core: skipped"
  exit 77
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for c in zstd lz4 none; do
  "$bench" generate "$dir/$c.mcap" --seconds 12 --compression "$c"
  "$bag" check "$dir/$c.mcap"
done
NODE_PATH=$modules node "$(dirname "$0")/foxglove_check.js" "$dir"/*.mcap

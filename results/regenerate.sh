#!/usr/bin/env bash
# Rebuild the reference outputs of every example mission: results/<mission name>/ for missions/*.yaml.
set -euo pipefail
cd "$(dirname "$0")/.."
for mission in missions/*.yaml; do
    grep -q "^sweep:" "$mission" && continue  # a sweep file, not a mission
    hyperik plan "$mission" --quiet
done
du -sh results

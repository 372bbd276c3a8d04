#!/usr/bin/env bash
# Rebuild the reference outputs of every example mission: results/reference/<mission name>/ for missions/*.yaml
# (a plan's default folder is results/<mission name>/, which git ignores).
set -euo pipefail
cd "$(dirname "$0")/.."
for mission in missions/*.yaml; do
    grep -q "^sweep:" "$mission" && continue  # a sweep file, not a mission
    name=$(python -c 'import sys, yaml; print(yaml.safe_load(open(sys.argv[1]))["name"])' "$mission")
    hyperik plan "$mission" --quiet --out "results/reference/$name"
done
du -sh results/reference

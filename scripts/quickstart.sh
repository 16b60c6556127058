#!/usr/bin/env bash
# Set up .venv (if needed) and run the main job on its defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/python evaluate.py --paper --out reports/paper "$@"

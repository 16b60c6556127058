#!/usr/bin/env bash
# Set up .venv (if needed) and run the main job on its defaults:
#   1. train PPO on DrillString-v0 (hyperparams/ppo.yml: 30k steps, about a minute on 2 cores) -> logs/ppo/DrillString-v0_<k>
#   2. compare it with the paper's heuristics and classical controllers -> reports/policies/report.md
#   3. the paper reproduction -> reports/paper/report.md
# Extra arguments go to train.py (e.g. --algo sac -n 20000).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python train.py --seed 0 -f logs "$@"
algo=ppo
for a in "$@"; do [ "${prev:-}" = "--algo" ] && algo=$a; prev=$a; done
run=$(ls -td logs/"$algo"/DrillString-v0_* | head -n 1)
.venv/bin/python evaluate.py --policies --model "$run" --out reports/policies
.venv/bin/python evaluate.py --paper --out reports/paper
echo "reports: reports/policies/report.md, reports/paper/report.md"

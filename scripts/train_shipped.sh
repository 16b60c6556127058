#!/usr/bin/env bash
# Train the shipped agents of models/ (issue 7): PPO with surface observations, PPO with
# downhole (mud-pulse telemetry) observations and SAC with surface observations, five training
# seeds each, with the project's hyperparameters (hyperparams/*.yml), then copy the final
# models (zip, config, VecNormalize statistics, SHA256SUMS) into models/:
#   models/ppo/DrillString-v0_1..5   surface, seeds 0-4
#   models/ppo/DrillString-v0_6..10  downhole, seeds 0-4
#   models/sac/DrillString-v0_1..5   surface, seeds 0-4
# Usage: bash scripts/train_shipped.sh [RUN_DIR (default logs_shipped)]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-logs_shipped}
py=.venv/bin/python
for seed in 0 1 2 3 4; do
  $py train.py --algo ppo --seed "$seed" -f "$out/surface"
  $py train.py --algo ppo --seed "$seed" -f "$out/downhole" --env-kwargs observation_mode:"'downhole'"
  $py train.py --algo sac --seed "$seed" -f "$out/surface"
done
ship() {  # ship SRC_RUN DEST_RUN
  rm -rf "$2"
  mkdir -p "$2/DrillString-v0"
  cp "$1/DrillString-v0.zip" "$1/SHA256SUMS" "$2/"
  cp "$1/DrillString-v0/args.yml" "$1/DrillString-v0/config.yml" "$1/DrillString-v0/vecnormalize.pkl" "$2/DrillString-v0/"
  (cd "$2" && grep -E ' (DrillString-v0\.zip|DrillString-v0/vecnormalize\.pkl)$' SHA256SUMS > SHA256SUMS.tmp && mv SHA256SUMS.tmp SHA256SUMS && sha256sum -c --quiet SHA256SUMS)
}
rm -rf models/ppo models/sac
for k in 1 2 3 4 5; do
  ship "$out/surface/ppo/DrillString-v0_$k" "models/ppo/DrillString-v0_$k"
  ship "$out/downhole/ppo/DrillString-v0_$k" "models/ppo/DrillString-v0_$((k + 5))"
  ship "$out/surface/sac/DrillString-v0_$k" "models/sac/DrillString-v0_$k"
done
echo "shipped: models/ppo/DrillString-v0_1..10, models/sac/DrillString-v0_1..5"

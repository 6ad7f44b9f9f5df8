#!/usr/bin/env bash
# The whole LatentPilot recipe on this machine: scenes and episodes for three disjoint splits (each from its own
# seed), oracle demonstrations of the training and validation splits, the imitation bootstrap, PilotLoop rounds
# and an evaluation on the unseen test scenes after each stage. Everything goes to runs/latentpilot/; the final
# model is copied here (model.safetensors + model.json, with report.json and train_log.jsonl beside it).
#   models/latentpilot/recipe.sh [ROUNDS]     (default 0 PilotLoop rounds: the committed model is the bootstrap;
#                                              a round did not raise SR in our measurement, see README)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
rounds="${1:-0}"
work="$root/runs/latentpilot"
g="$root/gaitgap"
mkdir -p "$work"
start=$(date +%s)

# Splits: seen (train) and unseen (val, test) scenes, generated from different seeds.
split() { # name scene-seed scene-count episode-seed episodes-per-scene
  local name=$1
  # A split left by an older recipe with another house count is made again, with its recorded data.
  if [ -f "$work/$name.json.gz" ] && [ "$(ls -d "$work/scenes_$name"/house_* 2>/dev/null | wc -l)" != "$3" ]; then
    rm -rf "$work/$name.json.gz" "$work/${name}_gt.json.gz" "$work/scenes_$name" "$work/data_$name"
  fi
  if [ ! -f "$work/$name.json.gz" ]; then
    "$g" scenes generate --seed "$2" --count "$3" --out "$work/scenes_$name" >/dev/null
    "$g" episodes generate --scenes "$work/scenes_$name" --per-scene "$5" --seed "$4" \
      --out "$work/$name.json.gz" >/dev/null
  fi
}
split train 1001 36 11 15
split val 2002 3 22 10
split test 3003 5 33 20

for name in train val; do
  if [ ! -f "$work/data_$name/dataset.json" ]; then
    rm -rf "$work/data_$name"
    "$g" dataset collect --scenes "$work/scenes_$name" --episodes "$work/$name.json.gz" \
      --out "$work/data_$name" --robot h1 --exec flash --image-size 64
  fi
done

"$g" train --config "$root/models/latentpilot/recipe.toml" --pilotloop "$rounds"

here="$root/models/latentpilot"
cp "$work/train/model.safetensors" "$work/train/model.json" "$work/train/report.json" \
  "$work/train/train_log.jsonl" "$here/"
echo "recipe finished in $(( $(date +%s) - start )) s; model in $here"

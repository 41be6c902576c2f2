#!/usr/bin/env bash
# Remakes docs/images/mlflow_experiment.png and docs/images/mlflow_sweep_parent.png: a small local
# store with a few follow runs (two variants of one object), a follow sweep and a training, shown by
# `mlflow ui` and photographed by headless Chromium on first opening the links touchlab prints.
# Needs the Debian package chromium (apt-get install -y chromium) and touchlab's venv (scripts/setup.sh).
# Usage: scripts/mlflow_screenshots.sh [PORT]   (about 5 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
PORT=${1:-5055}
BIN=${TOUCHLAB_BIN:-$REPO/.venv/bin}
WORK=$(mktemp -d)
export TOUCHLAB_OUTPUTS=$WORK/outputs
STORE="sqlite:///$WORK/outputs/mlflow.db"
cd "$WORK"

"$BIN/touchlab" follow perception=oracle object=clover max_steps=40
"$BIN/touchlab" follow perception=oracle object=clover max_steps=40 policy.step_mm=6
"$BIN/touchlab" follow -m perception=oracle object=disk,brick max_steps=10
"$BIN/touchlab" collect taps=40 dataset=train
"$BIN/touchlab" train dataset=train max_epochs=3 batch_size=16

"$BIN/mlflow" ui --backend-store-uri "$STORE" --host 127.0.0.1 --port "$PORT" > "$WORK/mlflow_ui.log" 2>&1 &
SERVER=$!
trap 'kill "$SERVER" 2>/dev/null || true' EXIT
for _ in $(seq 60); do curl -sf "http://127.0.0.1:$PORT/health" >/dev/null && break; sleep 1; done

read -r EXPERIMENT PARENT < <("$BIN/python" - "$STORE" <<'PY'
import sys
import mlflow
client = mlflow.MlflowClient(sys.argv[1])
experiment = client.get_experiment_by_name("follow").experiment_id
(parent,) = client.search_runs([experiment], "tags.`touchlab.multirun` = 'true'")
print(experiment, parent.info.run_id)
PY
)
QUERY="?workflowType=machine_learning"   # the link touchlab prints: the UI's "Model training" view
shoot() {
  chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1400,900 \
    --virtual-time-budget=15000 --screenshot="$1" "$2"
}
shoot "$REPO/docs/images/mlflow_experiment.png" "http://127.0.0.1:$PORT/#/experiments/$EXPERIMENT$QUERY"
shoot "$REPO/docs/images/mlflow_sweep_parent.png" "http://127.0.0.1:$PORT/#/experiments/$EXPERIMENT/runs/$PARENT$QUERY"
echo "[mlflow_screenshots] wrote docs/images/mlflow_experiment.png and docs/images/mlflow_sweep_parent.png (store: $WORK)"

#!/bin/bash
# The retrain of every racing model with checkpoint selection (the standard budget since
# 2026-12-16), resumable: rerun it and it continues where it stopped. From the repo root:
#   nohup scripts/racing/retrain_selected.sh > runs/racing-selected/chain.log 2>&1 &
# 1. adopt_selection.py (idempotent) re-selects the runs whose training selection leaves unchanged;
# 2. the sac-based imitation agents, all seeds; 3. the ppo-based ones, seeds 0 and 2 (seed 1 is
#    adopted when its demonstrations match); 4. the full command: trains whatever is still
#    missing, evaluates every model on both tracks, writes docs/results/racing and publishes.
set -e
cd "$(dirname "$0")/../.."
PY=".venv/bin/python"
M=runs/racing-selected
mkdir -p $M
nice -n 10 $PY scripts/racing/adopt_selection.py >> $M/adopt.log 2>&1 &
ADOPT=$!
nice -n 5 $PY -m racing.experiments --agents sac-gail-0.1 sac-gail-0.5 sac-gail-bc-0.1 sac-gail-bc-0.5 --seeds 0 1 2 \
  --budget standard --models $M --out $M/out-sacimit --workers 2
nice -n 5 $PY -m racing.experiments --agents ppo-gail-0.1 ppo-gail-0.5 ppo-gail-bc-0.1 ppo-gail-bc-0.5 --seeds 0 2 \
  --budget standard --models $M --out $M/out-ppoimit --workers 2
wait $ADOPT
nice -n 5 $PY -m racing.experiments --seeds 0 1 2 --budget standard --models $M --out docs/results/racing --workers 2 \
  --publish docs/results/racing/models
echo "retrain done $(date)"

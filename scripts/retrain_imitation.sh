#!/usr/bin/env bash
# Retrain every GAIL and BC racing agent with the fixed GAIL/BC (issue 20), plus the constant-offset
# controls, at the standard budget over seeds 0-2, one run at a time. Resumable: a run whose final
# model, selection.json and timings.json exist is skipped; a run interrupted in its checkpoint
# selection finishes the selection only (racing.training --finish-selection); any other unfinished run
# is started again from scratch (training is deterministic per seed). Start it (one worker, shared 2-core machine) with
#
#     mkdir -p runs/imitation-v2
#     nohup nice -n 10 scripts/retrain_imitation.sh > runs/imitation-v2/chain.log 2>&1 &
#
# SEEDS (default "0 1 2") picks the seeds one chain trains. Two chains can share the work, on
# disjoint SEEDS or on the same ones: a chain claims a run with an exclusive flock on
# $OUT/locks/<run>.lock and skips a run another live chain holds (see claim). To keep chains from
# starting a run, hold its lock yourself: flock -n $OUT/locks/<run>.lock sleep 100000 &
# OUT (default runs/imitation-v2) holds <agent>_s<seed>/ run directories and logs/<agent>_s<seed>.log.
# A finished run's publishable files (the inference-only policy, as benchmarks.learners.sb3.export_inference
# writes it, its config, demonstrations' provenance (demos.json; GAIL/BC runs), selection, timings and curves, under 1 MB) are copied to KEEP (default results-artefacts/racing/imitation-v2/<agent>_s<seed>/), which is
# committed: runs/ does not outlive a session, so a run kept there counts as finished in the next one.
set -u
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/imitation-v2}
KEEP=${KEEP:-results-artefacts/racing/imitation-v2}
PY=${PY:-.venv/bin/python}
SEEDS=${SEEDS:-0 1 2}
KEPT_FILES=(config.yaml demos.json policy.json policy.safetensors selection.json timings.json training_curve.csv)
mkdir -p "$OUT/logs" "$OUT/locks"
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

ORDER=(ppo-offset-0.1 ppo-offset-0.5 sac-gail-0.1 ppo-gail-0.1 ppo-gail-bc-0.1 sac-gail-bc-0.1
       sac-gail-0.5 ppo-gail-0.5 ppo-gail-bc-0.5 sac-gail-bc-0.5 ppo-gail-logit-0.1 ppo-gail-logit-0.5)
# The last two (the centred GAIL reward) were added when the offset controls showed that an offset stops PPO.
# AGENTS (a space-separated list) trains those instead: AGENTS="ppo sac" retrains the baselines without
# imitation with the same code as the variants (the published ppo and sac predate a reward rule, 5e3fb2c).
if [[ -n ${AGENTS:-} ]]; then read -ra ORDER <<< "$AGENTS"; fi

done_run() {
    local d=$1
    [[ -f $d/policy.safetensors && -f $d/policy.json && -f $d/selection.json && -f $d/timings.json ]]
}

keep_run() {  # copy a finished run's publishable files to KEEP, the policy as its inference-only copy
    local run=$1 f
    mkdir -p "$KEEP/$run"
    for f in "${KEPT_FILES[@]}"; do
        [[ $f == policy.* ]] && continue
        [[ -f $OUT/$run/$f ]] && cp "$OUT/$run/$f" "$KEEP/$run/$f"
    done
    "$PY" -c "import sys; from benchmarks.learners.sb3 import export_inference; export_inference(sys.argv[1], sys.argv[2])" \
        "$OUT/$run" "$KEEP/$run"
}

claim() {  # claim a run for this chain; false if another live chain holds it
    # An exclusive flock on $OUT/locks/<run>.lock, held on an open descriptor for as long as this chain
    # (and the trainer it starts, which inherits the descriptor) works on the run. The kernel drops it when
    # the holder exits, so a stopped session leaves no stale lock to take over, and flock -n is atomic:
    # two chains reaching the same run at the same instant cannot both get it.
    exec {LOCK_FD}>"$OUT/locks/$1.lock"
    flock -n "$LOCK_FD" && return 0
    exec {LOCK_FD}>&-
    return 1
}
release() { exec {LOCK_FD}>&-; }  # closing the descriptor drops the lock; the empty lock file stays

failed=0
for seed in $SEEDS; do
    for agent in "${ORDER[@]}"; do
        run=${agent}_s${seed}
        dir=$OUT/$run
        if done_run "$KEEP/$run"; then
            echo "$(date -u +%FT%TZ) skip $run (finished, kept in $KEEP)"
            continue
        fi
        if ! claim "$run"; then
            echo "$(date -u +%FT%TZ) skip $run (another chain is on it)"
            continue
        fi
        if done_run "$dir"; then
            keep_run "$run"
            release "$run"
            echo "$(date -u +%FT%TZ) skip $run (finished)"
            continue
        fi
        if [[ -f $dir/policy.json && ! -f $dir/selection.json ]]; then  # interrupted after learning?
            echo "$(date -u +%FT%TZ) finish selection of $run"
            if "$PY" -m racing.training "$agent" --out "$dir" --finish-selection --threads 1 >> "$OUT/logs/$run.log" 2>&1; then
                keep_run "$run"
                release "$run"
                echo "$(date -u +%FT%TZ) done $run (selection resumed)"
                continue
            fi
            echo "$(date -u +%FT%TZ) $run had not finished learning: training it again"
        fi
        rm -rf "$dir"  # an interrupted attempt: start it again
        echo "$(date -u +%FT%TZ) train $run"
        if "$PY" -m racing.training "$agent" --budget standard --seed "$seed" --out "$dir" --threads 1 > "$OUT/logs/$run.log" 2>&1; then
            keep_run "$run"
            release "$run"
            echo "$(date -u +%FT%TZ) done $run: $("$PY" -c "import json,sys; t=json.load(open(sys.argv[1])); print(f\"learn {t['learn_s']/60:.1f} min, total {t['total_s']/60:.1f} min, selected {t.get('selected_timesteps')}\")" "$dir/timings.json")"
        else
            echo "$(date -u +%FT%TZ) FAILED $run (see $OUT/logs/$run.log)"
            failed=$((failed + 1))
            release "$run"
        fi
    done
done
echo "$(date -u +%FT%TZ) chain finished, $failed failed run(s)"
[[ $failed -eq 0 ]]

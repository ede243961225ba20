#!/usr/bin/env bash
# Race every kept run of the imitation retrain (issue 20) with the paper's protocol, as the published
# models were raced: 20 races of 5 laps on the oval, every car driven by the run's policy, race seed
# racing.protocol.EVAL_SEED_OFFSET (10,000) + the run's training seed. Writes, per run directory,
# protocol.csv (one row per race) and protocol-summary.json (the summary racing.protocol prints),
# each through a temporary file and a rename, so an interrupted run leaves nothing half-written and a
# rerun races only the runs without a summary. Runs none of whose selection races had a finisher are
# raced last (every race runs to the cut). Start it (one worker) with
#
#     nohup scripts/racing/protocol_kept.sh > runs/imitation-v2/protocol.log 2>&1 &
#
# KEEP (default results-artefacts/racing/imitation-v2) holds the kept <agent>_s<seed>/ directories.
# TRACK=circuit races them on the track they were not trained on instead, into protocol-circuit.csv and
# protocol-circuit-summary.json; RUNS (a glob, default every run) restricts which runs are raced, and
# SHARD=i/n races every n-th of them from the i-th (0-based), for n workers side by side:
#
#     TRACK=circuit RUNS='*-gail-*' SHARD=0/2 nohup scripts/racing/protocol_kept.sh > circuit0.log 2>&1 &
set -u
cd "$(dirname "$0")/../.."
KEEP=${KEEP:-results-artefacts/racing/imitation-v2}
PY=${PY:-.venv/bin/python}
TRACK=${TRACK:-oval}
RUNS=${RUNS:-*}
SHARD=${SHARD:-0/1}
shard=${SHARD%/*} shards=${SHARD#*/}
if [[ $TRACK == oval ]]; then out=protocol; else out=protocol-$TRACK; fi
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
never_finished() {  # no car of any selection race of the run finished: its protocol races all run to the 10,000-step cut
    "$PY" -c "import json, sys; s = json.load(open(sys.argv[1])); sys.exit(0 if all(c['dnf'] >= 5 for c in s['checkpoints']) else 1)" "$1/selection.json"
}

failed=0
i=-1
for pass in racing never; do  # runs that race first, the slow never-finishing ones (the offset controls) after
for dir in "$KEEP"/$RUNS/; do
    dir=${dir%/}
    run=$(basename "$dir")
    agent=${run%_s*}
    seed=${run##*_s}
    [[ $run == *_s[0-9]* && -f $dir/policy.safetensors && -f $dir/selection.json ]] || continue  # not a finished run
    i=$((i + 1))
    (( i % shards == shard )) || continue
    if never_finished "$dir"; then [[ $pass == never ]] || continue; else [[ $pass == racing ]] || continue; fi
    if [[ -f $dir/$out-summary.json ]]; then
        echo "$(date -u +%FT%TZ) skip $run (raced)"
        continue
    fi
    echo "$(date -u +%FT%TZ) $out $run"
    if "$PY" -m racing.protocol "$agent" --model "$dir" --track "$TRACK" --seed $((10000 + seed)) \
        --csv "$dir/$out.csv.tmp" > "$dir/$out-summary.json.tmp"; then
        mv "$dir/$out.csv.tmp" "$dir/$out.csv"
        mv "$dir/$out-summary.json.tmp" "$dir/$out-summary.json"
        echo "$(date -u +%FT%TZ) done $run"
    else
        echo "$(date -u +%FT%TZ) FAILED $run"
        rm -f "$dir/$out.csv.tmp" "$dir/$out-summary.json.tmp"
        failed=$((failed + 1))
    fi
done
done
echo "$(date -u +%FT%TZ) $out of the kept runs finished, $failed failed"
[[ $failed -eq 0 ]]

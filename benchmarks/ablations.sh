#!/usr/bin/env bash
# The ablation table of docs/results.md: each design choice switched off on its own, everything else as in
# the quick preset, evaluated on the 20 held-out block-wall tasks. Usage: benchmarks/ablations.sh STORE [SEED]
# [PRESET]; PRESET (default quick) is the one every run uses, `tiny` for a check that the script runs.
set -euo pipefail
store=${1:?usage: benchmarks/ablations.sh STORE [SEED] [PRESET]}
seed=${2:-0}
preset=${3:-quick}
common=(--store "$store" --preset "$preset" --seed "$seed" --quiet --json)
row() {  # name, then the JSON of an evaluation on stdin
  python3 -c "import json,sys; d=json.load(sys.stdin); print('| $1 | {success_rate:.2f} | {blocked_success_rate:.2f} | {feasibility:.3f} | {fidelity:.3f} | {completeness:.2f} | {steps:.0f} |'.format(**d))"
}
htm run --domain wall "${common[@]}" >/dev/null
dataset=$(htm ls --store "$store" --kind dataset --json | python3 -c "import json,sys; print(json.load(sys.stdin)['artifacts'][0]['id'])")
cvae=$(htm train-cvae --dataset "$dataset" "${common[@]}" | python3 -c "import json,sys; print(json.load(sys.stdin)['id'])")
cpc=$(htm train-cpc --dataset "$dataset" --cvae "$cvae" "${common[@]}" | python3 -c "import json,sys; print(json.load(sys.stdin)['id'])")
inverse=$(htm train-inverse --dataset "$dataset" "${common[@]}" | python3 -c "import json,sys; print(json.load(sys.stdin)['id'])")
models=(--cvae "$cvae" --inverse "$inverse")
echo "| variant | success | success (blocked) | feasibility | fidelity | completeness | mean steps |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
htm evaluate "${models[@]}" --connectivity "$cpc" "${common[@]}" | row "HTM ($preset preset)"
htm evaluate "${models[@]}" --connectivity "$cpc" --samples 300 "${common[@]}" | row "300 samples instead of 1000"
htm evaluate "${models[@]}" --connectivity "$cpc" --no-prune "${common[@]}" | row "no pruning"
htm evaluate "${models[@]}" --connectivity "$cpc" --weight energy "${common[@]}" | row "energy weight 1/f"
htm evaluate "${models[@]}" --connectivity "$cpc" --replan-every 100000 "${common[@]}" | row "no periodic replanning"
htm evaluate "${models[@]}" --connectivity "$cpc" --keep-implausible "${common[@]}" | row "implausible hallucinations kept in the graph"
htm evaluate "${models[@]}" --connectivity "$cpc" --no-avoid-stalled "${common[@]}" | row "stalled waypoints not avoided"
htm evaluate "${models[@]}" --connectivity "$cpc" --keep-implausible --no-avoid-stalled "${common[@]}" | row "neither"
for variant in "--hallucinated-negatives 0|no CVAE samples as CPC negatives" \
               "--no-init-from-cvae|CPC encoder not initialised from the CVAE"; do
  flags=${variant%%|*}
  name=${variant#*|}
  # shellcheck disable=SC2086
  other=$(htm train-cpc --dataset "$dataset" --cvae "$cvae" $flags "${common[@]}" | python3 -c "import json,sys; print(json.load(sys.stdin)['id'])")
  htm evaluate "${models[@]}" --connectivity "$other" "${common[@]}" | row "$name"
done

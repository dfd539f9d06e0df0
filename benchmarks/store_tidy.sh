#!/bin/bash
# Store size before and after `htm gc`, after one `htm run` and two more evaluations:
#   benchmarks/store_tidy.sh PRESET STORE     (STORE is deleted first)
set -e
export MUJOCO_GL=${MUJOCO_GL:-egl}
P=$1
S=$2
HTM=${HTM:-.venv/bin/htm}
PY=${PY:-.venv/bin/python}
rm -rf "$S"
$HTM run --preset "$P" --store "$S" --json --quiet > "$S.run.json"
$HTM evaluate --preset "$P" --store "$S" --weight energy --json --quiet > "$S.eval2.json"
$HTM evaluate --preset "$P" --store "$S" --no-avoid-stalled --json --quiet > "$S.eval3.json"
$HTM verify --store "$S"
$PY benchmarks/lineage_bytes.py "$S"
$HTM gc --store "$S" --json > "$S.gc.json"
$PY -c "import json, sys; g = json.load(open(sys.argv[1])); print('gc: bytes before', g['bytes_before'], \
'after', g['bytes_after'], 'removed', len(g['removed']), 'artifacts and', len(g['stale_removed']), 'other files')" \
  "$S.gc.json"
$PY benchmarks/lineage_bytes.py "$S"
$HTM verify --store "$S"
$HTM evaluate --preset "$P" --store "$S" --no-avoid-stalled --json --quiet \
  | $PY -c "import json, sys; print('last evaluation cached after gc:', json.load(sys.stdin)['cached'])"

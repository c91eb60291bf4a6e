#!/usr/bin/env bash
# Converts ../shared/datasets/psb-tri (<Class>/<id>.off.gz, triangles) into a pure-quad dataset
# <OUT>/<Class>/{train,test}/<id>.obj of about 1,800 edges with `quadmesh convert`, using the
# benchmark's split rule (inside each class the 5th, 10th, 15th and 20th id are test).
#   scripts/convert-psb-tri.sh pair|split OUT [QUADMESH_BINARY] [PSB_TRI_DIR]
# QUADRIC=W passes `--quadric W` to every conversion (the simplifier's quadric-error weight).
# docs/RESULTS.md uses it for the cross-tessellation and conversion-method results.
set -euo pipefail
method=${1:?usage: convert-psb-tri.sh pair|split OUT [QUADMESH_BINARY] [PSB_TRI_DIR]}
out=${2:?usage: convert-psb-tri.sh pair|split OUT [QUADMESH_BINARY] [PSB_TRI_DIR]}
qm=${3:-target/release/quadmesh}
src=${4:-../shared/datasets/psb-tri}
for cdir in "$src"/*/; do
  class=$(basename "$cdir")
  i=0
  for id in $(ls "$cdir" | sed -n 's/\.off\.gz$//p' | sort -n); do
    i=$((i + 1))
    if [ $((i % 5)) -eq 0 ]; then split=test; else split=train; fi
    mkdir -p "$out/$class/$split"
    "$qm" convert "$cdir/$id.off.gz" "$out/$class/$split/$id.obj" \
      --target-edges 1800 --method "$method" ${QUADRIC:+--quadric "$QUADRIC"} > /dev/null
  done
done
echo "$out: $(find "$out" -name '*.obj' | wc -l) meshes"

#!/usr/bin/env bash
# COSEG (MeshCNN's triangle version with edge labels, ../shared/datasets/coseg) as labelled
# pure-quad segmentation sets, with `quadmesh convert` (docs/LABELS.md, "Converting a data set"):
#   OUT/<set>/{train,test}/<id>.obj     the quad mesh: labelled triangle pairing (never across a
#                                       label boundary), 1->4 split where a label region is odd,
#                                       simplified to the triangle mesh's edge count
#                                       (aliens 2,250, chairs and vases 1,500)
#   OUT/<set>/{train,test}/<id>.fseg    one 0-based label per quad (what training reads)
#   OUT/<set>/{train,test}/<id>.cover   per original triangle, the quad that covers it
#   OUT/<set>/{train,test}/<id>.source.json  the original mesh, .eseg and .seseg.gz
# for <set> = aliens (4 labels), chairs (3), vases (4); the shipped train/test split is kept.
# `quadmesh train --task segmentation --data OUT/<set>` reads the result (configs/coseg-*.toml).
# A mesh that cannot be converted is one line on stderr; the others still convert, and the
# script exits non-zero at the end. Nothing is written into the repository.
#   scripts/coseg.sh OUT [QUADMESH_BINARY] [COSEG_DIR]
set -euo pipefail
out=${1:?usage: coseg.sh OUT [QUADMESH_BINARY] [COSEG_DIR]}
# The default binary is the release build that `cargo xtask` makes (`cargo quadmesh`).
qm=${2:-"target/release/xtask quadmesh"}
src=${3:-../shared/datasets/coseg}
for set in aliens chairs vases; do
  [ -d "$src/coseg_$set" ] || { echo "coseg.sh: $src/coseg_$set: no such folder" >&2; exit 2; }
done
status=0
for spec in aliens:4:2250 chairs:3:1500 vases:4:1500; do
  IFS=: read -r set labels edges <<<"$spec"
  echo "coseg_$set:"
  $qm convert "$src/coseg_$set" "$out/$set" --method pair --target-edges "$edges" \
    --num-labels "$labels" | tail -n 2 || status=1
done
exit "$status"

#!/usr/bin/env bash
# SHREC'11 (MeshCNN's 500-face triangle version, ../shared/datasets/shrec11) as pure-quad data
# sets, with `quadmesh convert` and `quadmesh resplit` (docs/RESULTS.md, "SHREC'11"):
#   OUT/pair/<class>/{train,test}/T<id>.obj        triangle pairing alone (250 quads, 500 edges)
#   OUT/pair-split/<class>/{train,test}/T<id>.obj  pairing, then every quad split 1->4
#                                                  (1,000 quads, 2,000 edges, QuadZoo5-sized)
#   OUT/<conversion>-split10-d<D>/                 "split 10": 10 train / 10 test per class,
#                                                  drawn with seed D = 0, 1, 2 (split.tsv lists it)
# The split 16 of the shipped folders is kept as it is. Nothing is written into the repository.
#   scripts/shrec11.sh OUT [QUADMESH_BINARY] [SHREC11_DIR]
set -euo pipefail
out=${1:?usage: shrec11.sh OUT [QUADMESH_BINARY] [SHREC11_DIR]}
# The default binary is the release build that `cargo xtask` makes (`cargo quadmesh`).
qm=${2:-"target/release/xtask quadmesh"}
src=${3:-../shared/datasets/shrec11}
$qm convert "$src" "$out/pair" --method pair | tail -n 1
$qm convert "$out/pair" "$out/pair-split" --method split | tail -n 1
for conversion in pair pair-split; do
  for draw in 0 1 2; do
    $qm resplit "$out/$conversion" "$out/$conversion-split10-d$draw" --train 10 --seed "$draw"
  done
done

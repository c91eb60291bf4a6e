#!/usr/bin/env bash
# Held-out meshers for tessellation robustness (issue 20; docs/HELDOUT.md): pure-quad versions of
# ../shared/datasets/psb-tri (<Class>/<id>.off.gz, triangles) made without quadmesh's converter or
# its quad simplifier, in psb-quad's layout OUT/<mesher>/<Class>/{train,test}/<id>.obj, with the
# benchmark's split rule (inside each class the 5th, 10th, 15th and 20th id are test):
#   qem-pair4     QEM decimation to ~450 triangles, triangle pairing, one 1->4 split (~1,800 edges)
#   qem-tri3      QEM to ~300 triangles, 1->3 split of every triangle               (~1,800 edges)
#   qem-tri3-1k   QEM to ~167 triangles, 1->3 split                                  (~1,000 edges)
#   qem-tri3-4k   QEM to ~667 triangles, 1->3 split                                  (~4,000 edges)
#   qem-cc        QEM to ~150 triangles, 1->3 split, one Catmull-Clark step          (~3,600 edges)
#   qem-tri3-3k   QEM to ~500 triangles, 1->3 split                                  (~3,000 edges)
#   qem-pair4-1k  QEM to ~250 triangles, triangle pairing, one 1->4 split            (~1,000 edges)
#   orig-tri3     no decimation: psb-tri's own triangles, 1->3 split        (16,000-334,000 edges)
#   orig-pair4    no decimation: psb-tri's own triangles, pairing, 1->4 split (11,000-223,000 edges)
# qem-tri3-3k and qem-pair4-1k were made after the method of docs/RESULTS.md ("One forward pass on
# meshers quadmesh has never seen") was chosen and are kept out of every training and tuning
# decision, and so is orig-pair4 (added later; orig-tri3 took part in two decisions; docs/HELDOUT.md
# says which mesher was used for what). Every mesh is checked (valid pure-quad,
# closed, the input's genus and components); a shape that fails is one line on stderr, the others
# are still written, and the script exits non-zero at the end. Extra arguments go to the example
# (--only-test: the 76 test shapes only; --per-shape: one line per shape and mesher). Deterministic;
# 1.5-2 minutes for all 380 shapes on 2 busy cores (the 76 test shapes: about a minute). Counts and times: docs/HELDOUT.md.
#   scripts/heldout-meshers.sh OUT [PSB_TRI_DIR] [--only-test] [--per-shape]
set -euo pipefail
out=${1:?usage: heldout-meshers.sh OUT [PSB_TRI_DIR] [--only-test] [--per-shape]}
shift
src=../shared/datasets/psb-tri
if [ $# -gt 0 ] && [[ $1 != --* ]]; then
  src=$1
  shift
fi
cargo run --release -q -p quadmesh-ops --example heldout_meshers -- "$src" "$out" "$@"

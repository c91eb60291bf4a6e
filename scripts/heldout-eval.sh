#!/usr/bin/env bash
# One-pass accuracy of a trained psb-quad model on psb-quad and on the other tessellations of
# its 76 test shapes (issue 20; docs/RESULTS.md, "One forward pass on meshers quadmesh has never
# seen"), one line per data set: `quadmesh eval MODEL DATA`'s accuracy line.
#   scripts/heldout-eval.sh MODEL [--all]
# MODEL is a model or run folder (RUN/last for the final epoch). The data sets are
# ../shared/datasets/psb-quad, our own conversions target/psb-own/{pair,split}
# (scripts/convert-psb-tri.sh) and the tuning meshers under target/heldout
# (scripts/heldout-meshers.sh target/heldout --only-test). The three meshers kept out of every
# decision (qem-tri3-3k, qem-pair4-1k, orig-tri3) are scored only with --all: once per final
# model (orig-tri3's 110,000-edge meshes take about 5 minutes on 2 busy cores).
# QM names the quadmesh binary (default target/release/quadmesh).
set -euo pipefail
model=${1:?usage: heldout-eval.sh MODEL [--all]}
qm=${QM:-target/release/quadmesh}
sets=(../shared/datasets/psb-quad target/psb-own/pair target/psb-own/split
  target/heldout/qem-pair4 target/heldout/qem-tri3 target/heldout/qem-tri3-1k
  target/heldout/qem-tri3-4k target/heldout/qem-cc)
if [ "${2:-}" = --all ]; then
  sets+=(target/heldout/qem-tri3-3k target/heldout/qem-pair4-1k target/heldout/orig-tri3)
fi
for data in "${sets[@]}"; do
  if [ ! -d "$data" ]; then
    echo "$data: missing (see the commands above)"
    continue
  fi
  echo "$(basename "$data"): $("$qm" eval "$model" "$data" | grep '^accuracy')"
done

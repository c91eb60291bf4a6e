#!/usr/bin/env bash
# One-pass accuracy of a trained psb-quad model on psb-quad and on the other tessellations of
# its 76 test shapes (issue 20; docs/RESULTS.md, "One forward pass on meshers quadmesh has never
# seen"), one line per data set: `quadmesh eval MODEL DATA`'s accuracy line.
#   scripts/heldout-eval.sh MODEL [--all]
# MODEL is a model or run folder (RUN/last for the final epoch). The data sets are
# ../shared/datasets/psb-quad, our own conversions target/psb-own/{pair,split}
# (scripts/convert-psb-tri.sh) and the tuning meshers under target/heldout
# (scripts/heldout-meshers.sh target/heldout --only-test). The held-out meshers (qem-tri3-3k,
# qem-pair4-1k, kept out of every decision; orig-tri3, which took part in two; orig-pair4, kept
# out of every decision; docs/HELDOUT.md) are scored only with --all: once per final model
# (orig-tri3's and orig-pair4's meshes of 10,000-334,000 edges take about a minute each on 2 busy
# cores). QM names the quadmesh binary (default target/release/quadmesh). PRESIMPLIFY=N scores a
# copy of the model with model.canonical_presimplify = N (0: fine inputs are not simplified to
# the canonical size before the canonical step, as before 2026-12-24; docs/RESULTS.md), and
# REFINE=R one with model.canonical_refine = R (the refinement's multiple of the canonical edges).
set -euo pipefail
model=${1:?usage: [QM=BIN] [PRESIMPLIFY=N] [REFINE=R] heldout-eval.sh MODEL [--all]}
qm=${QM:-target/release/quadmesh}
if [ -n "${PRESIMPLIFY:-}${REFINE:-}" ]; then
  copy=$(mktemp -d)
  trap 'rm -rf "$copy"' EXIT
  cp "$model"/* "$copy"/
  python3 -c 'import json, sys
p = sys.argv[1] + "/model.json"
d = json.load(open(p))
if sys.argv[2]:
    d["model"]["canonical_presimplify"] = int(sys.argv[2])
if sys.argv[3]:
    d["model"]["canonical_refine"] = float(sys.argv[3])
json.dump(d, open(p, "w"), indent=2)' "$copy" "${PRESIMPLIFY:-}" "${REFINE:-}"
  model=$copy
fi
sets=(../shared/datasets/psb-quad target/psb-own/pair target/psb-own/split
  target/heldout/qem-pair4 target/heldout/qem-tri3 target/heldout/qem-tri3-1k
  target/heldout/qem-tri3-4k target/heldout/qem-cc)
if [ "${2:-}" = --all ]; then
  sets+=(target/heldout/qem-tri3-3k target/heldout/qem-pair4-1k target/heldout/orig-tri3
    target/heldout/orig-pair4)
fi
for data in "${sets[@]}"; do
  if [ ! -d "$data" ]; then
    echo "$data: missing (see the commands above)"
    continue
  fi
  echo "$(basename "$data"): $("$qm" eval "$model" "$data" | grep '^accuracy')"
done

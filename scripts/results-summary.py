#!/usr/bin/env python3
"""Writes a run's figures as a committed summary under docs/results/ (docs/RESULTS.md cites them;
crates/quadmesh-train/tests/figures.rs checks the docs against them).

    scripts/results-summary.py RUN_DIR OUT.json COMMAND COMMIT SOURCE

The file is RUN_DIR/summary.json (what `quadmesh train` wrote at the final epoch) with the
documented command and commit in front and a sentence on how the run was made (`source`) last.
"""
import json
import sys

if len(sys.argv) != 6:
    sys.exit(__doc__)
run, out, command, commit, source = sys.argv[1:]
with open(f"{run}/summary.json") as f:
    summary = json.load(f)
doc = {"command": command, "commit": commit}
# The run's own file has the two keys, empty: they keep their place and take the values.
doc.update({k: v for k, v in summary.items() if k not in doc})
doc["source"] = source
with open(out, "w") as f:
    json.dump(doc, f, indent=2)
    f.write("\n")
print(f"{out}: epoch {summary.get('epoch')}, test {summary.get('test_acc')}")

#!/usr/bin/env python3
"""ML10 results per meta-task: success rate and mean normalised score of each method's final
evaluation, from a study directory's runs (mean over seeds), as a markdown table.

    scripts/ml10_by_meta_task.py STUDY_DIR [--split test|train]

ML10's task index is 50·m + k for task k of meta-task m, in ML10(seed=1)'s training-class
order (physics_envs::tasks::ml10::MetaTask). The score's denominator R_expert − R_random is
negative on many reach, window-open, button-press-topdown, drawer-close and door-open tasks
(docs/environments/ml10.md), so the success rate is the readable column there.
"""

import argparse
import json
from collections import defaultdict
from pathlib import Path

META_TASKS = ["reach", "push", "pick-place", "door-open", "drawer-close",
              "button-press-topdown", "peg-insert-side", "window-open", "sweep", "basketball"]
TASKS_PER_META_TASK = 50


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", type=Path)
    parser.add_argument("--split", choices=["test", "train"], default="test")
    args = parser.parse_args()
    # method -> meta-task -> [(success, score)] over seeds and tasks
    table = defaultdict(lambda: defaultdict(list))
    for results in sorted(args.study.glob("runs/ml10__*__s*/results.json")):
        method = results.parent.name.split("__")[1]
        for task in json.loads(results.read_text())[args.split]["per_task"]:
            meta = META_TASKS[task["index"] // TASKS_PER_META_TASK]
            table[method][meta].append((task["success_rate"], task["normalized_score"]))
    if not table:
        raise SystemExit(f"{args.study}: no runs/ml10__*__s*/results.json")
    methods = sorted(table)
    print("| meta-task | " + " | ".join(f"{m} success | {m} score" for m in methods) + " |")
    print("|:---|" + "---:|" * (2 * len(methods)))
    for meta in META_TASKS + ["all"]:
        cells = []
        for m in methods:
            rows = [r for rs in table[m].values() for r in rs] if meta == "all" else table[m][meta]
            success = sum(r[0] for r in rows) / len(rows)
            score = sum(r[1] for r in rows) / len(rows)
            cells += [f"{100 * success:.0f} %", f"{score:.1f}"]
        print(f"| {meta} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

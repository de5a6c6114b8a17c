#!/usr/bin/env python3
"""Turn mpdt's metrics.jsonl logs into TensorBoard event files.

    python3 scripts/jsonl_to_tensorboard.py RUN_OR_FILE... --out tb/
    tensorboard --logdir tb/

Each argument is a metrics.jsonl file or a directory searched for them: a DT run's
`RUN/metrics.jsonl` (one line per training iteration, x = gradient step `step`) or a SAC
generation's `ROOT/streams/learner_NN.metrics.jsonl` (one line per episode, x = environment
step `global_step`). Every numeric or boolean field becomes a scalar under its own name;
mpdt already namespaces them as CleanRL does (`losses/...`, `charts/...`), and a nested
object such as a DT run's periodic evaluation `{"eval": {...}}` is flattened to
`eval/<field>`. Identifiers (`iter`, `task`, `episode`) and the x-axis field are not plotted.
Each input file gets its own TensorBoard run directory under --out, named after its path.

Needs `tensorboardX` (pip install tensorboardX); reading the result needs `tensorboard`.
"""

import argparse
import json
import sys
from pathlib import Path

# The x-axis field of each kind of log, in order of preference.
STEP_KEYS = ("global_step", "step")
# Fields that identify a line rather than measure something.
ID_KEYS = {"iter", "task", "episode"}


def find_logs(paths):
    """The metrics.jsonl files named or found under the given paths, sorted."""
    logs = []
    for p in map(Path, paths):
        if p.is_dir():
            logs.extend(sorted(p.rglob("*metrics.jsonl")))
        elif p.is_file():
            logs.append(p)
        else:
            raise SystemExit(f"jsonl_to_tensorboard: {p}: no such file or directory")
    if not logs:
        raise SystemExit("jsonl_to_tensorboard: no metrics.jsonl found under " + " ".join(paths))
    return logs


def scalars(record, prefix=""):
    """(tag, value) for every numeric or boolean field of a record, nested objects flattened."""
    for key, value in record.items():
        tag = f"{prefix}{key}"
        if isinstance(value, bool):
            yield tag, float(value)
        elif isinstance(value, (int, float)):
            if prefix or key not in ID_KEYS and key not in STEP_KEYS:
                yield tag, float(value)
        elif isinstance(value, dict):
            yield from scalars(value, prefix=f"{tag}/")


def step_of(record, path, line):
    for key in STEP_KEYS:
        if isinstance(record.get(key), int):
            return record[key]
    raise SystemExit(f"jsonl_to_tensorboard: {path}: line {line}: no integer {' or '.join(STEP_KEYS)}")


def run_name(log, roots):
    """The log's path relative to the argument it was found under, as a run directory name."""
    for root in roots:
        try:
            rel = log.resolve().relative_to(root.resolve())
        except ValueError:
            continue
        parts = [root.name] if root.is_dir() else []
        parts += list(rel.with_suffix("").parts) if rel.parts else [log.stem]
        return "__".join(p.replace(".", "_") for p in parts if p)
    return log.stem.replace(".", "_")


def convert(log, out_dir, writer_class):
    """Writes one log's scalars into out_dir; returns the number of lines read."""
    writer = writer_class(logdir=str(out_dir))
    lines = 0
    with open(log, encoding="utf-8") as f:
        for number, text in enumerate(f, start=1):
            if not text.strip():
                continue
            try:
                record = json.loads(text)
            except json.JSONDecodeError as e:
                raise SystemExit(f"jsonl_to_tensorboard: {log}: line {number}: {e}") from None
            if not isinstance(record, dict):
                raise SystemExit(f"jsonl_to_tensorboard: {log}: line {number}: not a JSON object")
            step = step_of(record, log, number)
            for tag, value in scalars(record):
                writer.add_scalar(tag, value, global_step=step)
            lines += 1
    writer.close()
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", help="metrics.jsonl files or directories holding them")
    parser.add_argument("--out", required=True, type=Path, help="TensorBoard log directory")
    args = parser.parse_args(argv)
    try:
        from tensorboardX import SummaryWriter
    except ImportError:
        raise SystemExit("jsonl_to_tensorboard: needs tensorboardX (pip install tensorboardX)") from None
    roots = [Path(p) for p in args.paths]
    for log in find_logs(args.paths):
        name = run_name(log, roots)
        n = convert(log, args.out / name, SummaryWriter)
        print(f"{log}: {n} lines -> {args.out / name}")


if __name__ == "__main__":
    sys.exit(main())

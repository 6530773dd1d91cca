"""The imitation-learning section of benchmarks/README.md, from benchmarks/results/il/*.json.

    uv run python -m benchmarks.il.table        (prints the section; `make bench` includes it)

One row per run of `benchmarks/il/run.py`; a fit check (eval on the training seeds) is labelled
as such, never as a result.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "results" / "il"
TARGETS = {"stack": 80, "pick-place": 80, "take-knife": 70}  # % success, issue 10


def _seeds(seeds: list[int]) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}..{seeds[-1]}"
    return ",".join(map(str, seeds[:5])) + ("..." if len(seeds) > 5 else "")


def load(results: Path = RESULTS) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(results.glob("*.json"))]


def markdown(results: Path = RESULTS) -> str:
    runs = load(results)
    head = (
        "### Imitation learning: lerobot-train -> lerobot-eval (state-based, CPU)\n\n"
        "Each row is one `uv run python -m benchmarks.il.run ...` (the command is in its JSON "
        "under `benchmarks/results/il/`): demos recorded with `collect`, cameras dropped with "
        "`lerobot-edit-dataset`, trained with `lerobot-train`, evaluated with `lerobot-eval` in "
        "`gym_oat/<Task>-v0` (`obs_type=state`, the task's full time limit) on seeds disjoint "
        "from the demos' (a *fit check* evaluates on the demos' own seeds: a diagnostic, not a "
        "result).\n"
    )
    if not runs:
        return head + "\nNo run recorded yet.\n"
    lines = [
        "| task | policy | source | demos | train steps | train [min] | loss | eval on | "
        "eval seeds | success | target |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in sorted(runs, key=lambda r: (r["task"], r["policy"], r["demos"], r["train_steps"])):
        fit = r.get("eval_on", "").startswith("training")
        target = TARGETS.get(r["task"])
        lines.append(
            f"| {r['task']} | {r['policy']} | {r['source']} | {r['demos']} | {r['train_steps']} | "
            f"{r['train_wall_s'] / 60:.0f} | {r.get('final_loss') or 'n/a'} | "
            f"{'fit check' if fit else 'held-out'} | {_seeds(r['eval_seeds'])} | "
            f"**{r['pc_success']:.0f} %** of {len(r['eval_seeds'])} | "
            f"{'-' if fit or target is None else f'>= {target} %'} |"
        )
    return head + "\n" + "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(markdown())

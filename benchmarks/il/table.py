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


NOTES = """
Runs of 2026-12-15 (2 cores shared with ~7 engineers, load average 12-32, `nice -n 5`,
`OMP_NUM_THREADS=1`): ACT (`dim_model` 128, `dim_feedforward` 512, 2 encoder layers, chunk 20,
10 action steps, lr 1e-4, batch 64) on the first 50 of 78 synthetic-operator stack demos,
1200 steps each (~5 epochs, far short of convergence):

- `uv run python -m benchmarks.il.run --task stack --demos 50 --steps 1200 --actions relative
  --policy-arg dim_model=128 --policy-arg dim_feedforward=512 --eval-episodes 50
  --eval-batch 10 --name rB`: trained in 49 min (wall), last logged loss 0.355 (L1 0.30 of the
  normalised action).
- the same with `--actions absolute --eval-batch 5 --name rA2`: trained in 51 min (wall), last
  logged loss 0.284 (L1 0.23; losses are not comparable across action modes, each is normalised by
its own action std).

`--from-run rB --eval-episodes 10 --eval-steps 450 --eval-batch 1 --name rB_quick10` (a quick
held-out check of rB's policy, 217 s): 0 of 10; rB's own 50-episode evaluation: 0 of 50
(seeds 100000..100049). In the rollout videos the arm descends onto
cube A and leaves without it for cube B: the probe's failure, not fixed by relative actions and
the std floor at this training length. rA2's evaluation was stopped for CPU. Every `lerobot-*`
worker had compiled torch and lerobot from source (`PYTHONDONTWRITEBYTECODE` is set on this
machine; the recipe now unsets it for its subprocesses).
Per-step cost on this load: ~2 s (model update 2.2 s, data 0.05-1.4 s); with
`OMP_NUM_THREADS=2` 16 s.

The earlier image-based run (`benchmarks/run_il.sh`: ACT on the cameras, 200 steps, 0 of 5) is
retired: its page had been edited by hand after the script wrote it, and this recipe replaces
it. Both are in the git history (commit 0d41aba).
"""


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
        return head + "\nNo evaluated run recorded yet (see the notes below).\n" + NOTES
    lines = [
        "| task | policy | actions | source | demos | train steps | train [min] | loss | eval on | "
        "eval seeds | success | target |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in sorted(runs, key=lambda r: (r["task"], r["policy"], r["demos"], r["train_steps"])):
        fit = r.get("eval_on", "").startswith("training")
        target = TARGETS.get(r["task"])
        lines.append(
            f"| {r['task']} | {r['policy']} | {r.get('actions', 'absolute')} | {r['source']} | "
            f"{r['demos']} | {r['train_steps']} | "
            f"{r['train_wall_s'] / 60:.0f} | {r.get('final_loss') or 'n/a'} | "
            f"{'fit check' if fit else 'held-out'} | {_seeds(r['eval_seeds'])} | "
            f"**{r['pc_success']:.0f} %** of {len(r['eval_seeds'])} | "
            f"{'-' if fit or target is None else f'>= {target} %'} |"
        )
    return head + "\n" + "\n".join(lines) + "\n" + NOTES


if __name__ == "__main__":
    sys.stdout.write(markdown())

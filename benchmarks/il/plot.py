"""Data efficiency of the imitation-learning recipe: held-out success vs number of demos, one
line per demo source, from the run JSONs under benchmarks/results/il/:

    uv run python -m benchmarks.il.plot [--task stack] [--out PNG]
    uv run python -m benchmarks.il.plot --sources [--out PNG]   (deliverable 3: who made the demos)

Only held-out evaluations of the same recipe on the same seeds enter (ACT, the given action
mode and hand-state setting, no velocities, evaluation from `--eval-seed`), one line per source
and per chunk size / VAE setting other than the recipe's and per actions run of each chunk;
where several runs share (line, demos), the one trained longest counts. Error bars: Wilson
95 % intervals over the evaluated episodes. Prints the table it plots (markdown) so that the
page and the figure agree.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks.il.run import EVAL_SEED, POLICY_ARGS
from benchmarks.il.table import RESULTS, load, uses_vae

RECIPE_CHUNK = POLICY_ARGS["act"]["chunk_size"]
RECIPE_VAE = POLICY_ARGS["act"]["use_vae"]


def line_label(run: dict) -> str:
    """One line per demo source, and per action chunk and VAE setting where a run's differ from
    the recipe's (another setting is another recipe, not a longer training of the same one),
    and per number of a chunk's actions run before re-planning where that is not the whole
    chunk (the recipe's since round 10; the earlier runs ran half of it)."""
    args = run.get("policy_args", {})
    chunk = int(args.get("chunk_size", RECIPE_CHUNK))  # "80" as `--policy-arg` records it
    ran = run.get("eval_policy_args", {}).get("n_action_steps", args.get("n_action_steps"))
    run_steps = chunk if ran is None else int(ran)  # what the evaluation ran
    vae = uses_vae(run)
    parts = [run["source"]]
    parts += [f"chunk {chunk}"] if chunk != RECIPE_CHUNK else []
    parts += [f"{run_steps} of {chunk} run"] if run_steps != chunk else []
    parts += ["VAE" if vae else "no VAE"] if vae != RECIPE_VAE else []
    return ", ".join(parts)


def points(
    runs: list[dict], task: str, actions: str, hand_state: bool, eval_seed: int = EVAL_SEED
) -> dict:
    """{line: {demos: run}} of the held-out runs of this recipe (the longest-trained one) whose
    evaluation started at `eval_seed` (one set of seeds for every point)."""
    out: dict[str, dict[int, dict]] = {}
    for r in runs:
        if (
            r["task"] != task
            or r["eval_seeds"][0] != eval_seed
            or r["policy"] != "act"
            or r.get("obs", "state") != "state"
            or r.get("actions") != actions
            or bool(r.get("hand_state", True)) != hand_state
            or r.get("state_velocity")
            or r.get("object_relative")
            or r.get("eval_on", "").startswith("training")
            or set(r.get("eval_policy_args", {})) - {"n_action_steps"}  # a label, not a recipe
        ):
            continue
        by_demos = out.setdefault(line_label(r), {})
        best = by_demos.get(r["demos"])
        if best is None or r["train_steps"] > best["train_steps"]:
            by_demos[r["demos"]] = r
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="stack")
    p.add_argument("--actions", default="absolute", choices=("absolute", "relative"))
    p.add_argument("--hand-state", action="store_true", help="runs whose policy saw the hand")
    p.add_argument("--results", type=Path, default=RESULTS)
    p.add_argument("--eval-seed", type=int, default=EVAL_SEED, help="first eval seed of the runs")
    p.add_argument("--out", type=Path, default=None, help="PNG (default beside the JSONs)")
    p.add_argument(
        "--sources", action="store_true", help="instead: success per demo source (one recipe)"
    )
    a = p.parse_args(argv)
    if a.sources:
        return plot_sources(load(a.results), a.out or a.results / "pick-place_sources.png")
    from collect.bench import wilson_ci

    pts = points(load(a.results), a.task, a.actions, a.hand_state, a.eval_seed)
    if not pts:
        raise SystemExit(f"plot: no held-out {a.task} runs with {a.actions} actions in {a.results}")
    print("| demos from | demos | train steps | eval episodes | success | 95 % CI |")
    print("| --- | ---: | ---: | ---: | ---: | --- |")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for source, by_demos in sorted(pts.items()):
        xs, ys, lo, hi = [], [], [], []
        for demos in sorted(by_demos):
            r = by_demos[demos]
            n = len(r["successes"])
            k = sum(r["successes"])
            low, high = wilson_ci(k, n)
            xs.append(demos)
            ys.append(100.0 * k / n)
            lo.append(100.0 * k / n - 100.0 * low)
            hi.append(100.0 * high - 100.0 * k / n)
            print(
                f"| {source} | {demos} | {r['train_steps']} | {n} | {100.0 * k / n:.0f} % | "
                f"{100 * low:.0f}-{100 * high:.0f} % |"
            )
        line = ax.errorbar(xs, ys, yerr=[lo, hi], marker="o", capsize=3, label=source)
        for x, y, demos in zip(xs, ys, sorted(by_demos), strict=True):
            steps = by_demos[demos]["train_steps"]
            ax.annotate(f"{steps / 1000:g}k", (x, y), xytext=(5, 3), textcoords="offset points",
                        fontsize=7, color=line[0].get_color())  # fmt: skip
    ax.set_xscale("log")
    ax.set_xticks(sorted({d for b in pts.values() for d in b}))
    ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.set_ylim(0, 100)
    ax.set_xlabel("demonstrations")
    ax.set_ylabel("held-out success [%]  (labels: training steps)")
    hand = "with" if a.hand_state else "without"
    ax.set_title(f"{a.task}: ACT, {a.actions} actions, state {hand} the hand's joints")
    ax.grid(alpha=0.3)
    ax.legend(title="demos from")
    out = a.out or a.results / f"{a.task}_success_vs_demos.png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"\nplot: {out}", file=sys.stderr)
    return 0


def plot_sources(runs: list[dict], out: Path) -> int:
    """Bars of held-out success per demo source (`table.source_runs`), Wilson 95 % intervals."""
    from benchmarks.il.table import SOURCE_RECIPE, SOURCE_WHO, source_runs
    from collect.bench import wilson_ci

    rows = source_runs(runs)
    order = [s for s in SOURCE_WHO if s in rows]  # the table's order
    if not order:
        raise SystemExit(f"plot: no run of the source recipe {SOURCE_RECIPE} in the results")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    print("| demos from | eval episodes | success | 95 % CI |")
    print("| --- | ---: | ---: | --- |")
    for i, src in enumerate(order):
        ok = rows[src]["successes"]
        k, n = sum(ok), len(ok)
        low, high = wilson_ci(k, n)
        y = 100.0 * k / n
        ax.bar(i, y, color="tab:orange" if src == "synthetic" else "tab:blue", alpha=0.8)
        ax.errorbar(i, y, yerr=[[y - 100 * low], [100 * high - y]], color="k", capsize=4)
        ax.annotate(f"{y:.0f} %", (i, 4), ha="center", fontsize=10, color="white")
        print(f"| {src} | {n} | {y:.0f} % | {100 * low:.0f}-{100 * high:.0f} % |")
    ax.set_xticks(range(len(order)), order)
    ax.set_ylim(0, 105)
    ax.set_ylabel("held-out success [%]")
    ax.set_title(f"pick-place, {SOURCE_RECIPE['demos']} demos each, ACT, "
                 f"{SOURCE_RECIPE['train_steps']} steps", fontsize=10)  # fmt: skip
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"\nplot: {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

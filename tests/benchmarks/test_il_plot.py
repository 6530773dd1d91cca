"""`python -m benchmarks.il.plot`: the table it prints (and plots) from run JSONs, checked
against the runs' own per-episode successes and an independent Wilson interval."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _run_json(path: Path, demos: int, steps: int, successes: list[bool], **extra) -> None:
    r = {
        "task": "stack",
        "policy": "act",
        "obs": "state",
        "actions": "absolute",
        "hand_state": False,
        "state_velocity": False,
        "source": "expert",
        "demos": demos,
        "train_steps": steps,
        "eval_on": "held-out seeds",
        "eval_policy_args": {},
        "policy_args": {"chunk_size": 40, "use_vae": False},  # the recipe's, as run.py records
        "successes": successes,
        "eval_seeds": list(range(100_000, 100_000 + len(successes))),
        "pc_success": 100.0 * sum(successes) / len(successes),
    }
    path.write_text(json.dumps(r | extra))


def _wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def test_plot_prints_the_longest_trained_held_out_run_per_demo_count(tmp_path):
    _run_json(tmp_path / "a.json", 10, 2000, [True] + [False] * 9)
    _run_json(tmp_path / "b.json", 100, 2000, [True] * 10 + [False] * 10)
    _run_json(tmp_path / "c.json", 100, 4000, [True] * 14 + [False] * 6)  # the longest: counts
    _run_json(tmp_path / "d.json", 100, 9000, [True] * 20, eval_on="training seeds (fit check)")
    _run_json(tmp_path / "e.json", 100, 9000, [True] * 20, actions="relative")
    # evaluated on other seeds: not a point of the same table
    _run_json(tmp_path / "f.json", 100, 9000, [True] * 20, eval_seeds=list(range(200_000, 200_020)))
    png = tmp_path / "out.png"
    cmd = [
        sys.executable,
        "-m",
        "benchmarks.il.plot",
        "--results",
        str(tmp_path),
        "--out",
        str(png),
    ]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rows = [line.split("|")[1:-1] for line in r.stdout.splitlines() if line.startswith("| expert")]
    cells = [[c.strip() for c in row] for row in rows]
    assert [c[1:5] for c in cells] == [["10", "2000", "10", "10 %"], ["100", "4000", "20", "70 %"]]
    lo, hi = _wilson(14, 20)
    assert cells[1][5] == f"{100 * lo:.0f}-{100 * hi:.0f} %"
    assert png.stat().st_size > 10_000


def test_plot_without_matching_runs_is_one_line(tmp_path):
    cmd = [sys.executable, "-m", "benchmarks.il.plot", "--results", str(tmp_path)]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1


def test_a_run_with_another_chunk_or_vae_is_its_own_line_not_a_longer_training(tmp_path):
    recipe = {"chunk_size": "40", "n_action_steps": "40", "use_vae": False}  # as run.py records
    _run_json(tmp_path / "a.json", 100, 12000, [True] * 3 + [False] * 17, policy_args=recipe)
    _run_json(tmp_path / "b.json", 100, 9000, [True] * 6 + [False] * 14,
              policy_args={"chunk_size": 80, "n_action_steps": 40, "use_vae": False})  # fmt: skip
    _run_json(tmp_path / "c.json", 100, 3000, [True] * 5 + [False] * 15,
              policy_args={"chunk_size": "80", "use_vae": "true"})  # fmt: skip
    # an early run that left use_vae unset trained with LeRobot's default: the VAE on
    _run_json(tmp_path / "d.json", 50, 1200, [True] * 2 + [False] * 18,
              policy_args={"chunk_size": 40})  # fmt: skip
    # b's policy evaluated running its whole chunk: labelled by what the evaluation ran
    _run_json(tmp_path / "g.json", 100, 9000, [True] * 9 + [False] * 11,
              policy_args={"chunk_size": 80, "n_action_steps": 40, "use_vae": False},
              eval_policy_args={"n_action_steps": 80})  # fmt: skip
    # the earlier recipe re-planned after half of each chunk: not the same policy at eval
    _run_json(tmp_path / "e.json", 100, 6000, [True] * 8 + [False] * 12,
              policy_args={"chunk_size": 40, "n_action_steps": 20, "use_vae": False})  # fmt: skip
    cmd = [sys.executable, "-m", "benchmarks.il.plot", "--results", str(tmp_path)]
    cmd += ["--out", str(tmp_path / "out.png")]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rows = [[c.strip() for c in line.split("|")[1:-1]] for line in r.stdout.splitlines()]
    rows = [c for c in rows if c and c[0].startswith("expert")]
    assert [c[:5] for c in rows] == [
        ["expert", "100", "12000", "20", "15 %"],  # lines in the order of their labels
        ["expert, 20 of 40 run", "100", "6000", "20", "40 %"],
        ["expert, VAE", "50", "1200", "20", "10 %"],
        ["expert, chunk 80", "100", "9000", "20", "45 %"],
        ["expert, chunk 80, 40 of 80 run", "100", "9000", "20", "30 %"],
        ["expert, chunk 80, VAE", "100", "3000", "20", "25 %"],
    ]


def test_sources_plot_prints_each_source_at_the_recipe_with_its_interval(tmp_path):
    from benchmarks.il.table import SOURCE_RECIPE

    def write(name, source, successes, **over):
        r = dict(SOURCE_RECIPE, source=source, successes=successes, eval_on="held-out seeds")
        r.update(eval_seeds=list(range(100_000, 100_000 + len(successes))), train_wall_s=60.0)
        r.update(pc_success=100.0 * sum(successes) / len(successes), final_loss=0.1)
        r["policy_args"] = {"chunk_size": "80", "n_action_steps": "40"}  # as recorded
        r.update(over)
        (tmp_path / name).write_text(json.dumps(r))

    n = 50
    write("a.json", "expert", [True] * 49 + [False])
    write("b.json", "keyboard", [True] * 44 + [False] * 6)
    write("c.json", "synthetic", [True] * 50, train_steps=9000)  # another recipe: not a bar
    png = tmp_path / "src.png"
    cmd = [sys.executable, "-m", "benchmarks.il.plot", "--sources", "--results", str(tmp_path),
           "--out", str(png)]  # fmt: skip
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rows = {
        line.split("|")[1].strip(): line for line in r.stdout.splitlines() if line.startswith("| ")
    }
    assert set(rows) == {"demos from", "---", "expert", "keyboard"}
    lo, hi = _wilson(44, n)
    assert f"88 % | {100 * lo:.0f}-{100 * hi:.0f} %" in rows["keyboard"]
    assert png.stat().st_size > 10_000

"""Regenerate benchmarks/README.md: one command, every table with its command, machine, date.

    uv run python -m benchmarks.report [--quick]      (or: make bench)

Sections: env throughput and expert success; MediaPipe latency; OAT stage latency against
scipy references; whole-loop rates; wrist accuracy (Table II analogue); the synthetic operator
through the pipeline; task-completion time by interface (Fig. 10 analogue); the stored
imitation-learning runs (`benchmarks/results/il/*.json`, from `benchmarks/il/run.py`; training
takes too long to rerun here).
`--quick` uses fewer samples (a smoke run, not for publishing). `--only latency,accuracy`
reruns just those sections and replaces them in the existing page (each section sits between
`<!-- section: NAME -->` markers), leaving the others as they were last generated.
A full run replaces every marked section in place too: text outside the markers (analyses
written by hand under a table, e.g. the dexterous-hand traces) is kept, and a section the page
does not have yet is appended at the end.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def gpus() -> str:
    """The GPUs this machine has (names from nvidia-smi), or "no GPU"."""
    try:
        out = subprocess.run(
            ["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return "no GPU"
    names = [n.strip() for n in out.stdout.splitlines() if n.strip()] if out.returncode == 0 else []
    return ", ".join(names) if names else "no GPU"


def machine() -> str:
    """CPU model, core count, GPUs and MUJOCO_GL, read from this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {gpus()}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}"


def _completion_time(trials: int) -> str:
    from collect.operators import model_markdown

    out = HERE / "results" / "completion_time.json"
    cmd = [sys.executable, "-m", "collect", "bench", "--trials", str(trials), "--out", str(out)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    table = r.stdout.strip()
    return (
        "### Task completion time by interface (Fig. 10 analogue)\n\n"
        f"`uv run collect bench --trials {trials} --out benchmarks/results/completion_time.json`"
        f" ({time.perf_counter() - t0:.0f} s; seeds 0..{trials - 1}, the same scenes for "
        "every interface; ur5e_2f85). Success: 95 % Wilson interval; time: median of the "
        "successful trials with its 95 % bootstrap interval.\n\n"
        f"{table}\n\n"
        "![completion time](results/completion_time.png)\n\n"
        "**The operator model** (one for all three interfaces, `collect/operators.py`): it "
        "sees the robot and the objects as on the live view, late and with errors, never the "
        "env's exact state, the delta controller's target or the OAT pipeline's clutch anchor; "
        "it plans the task on what it sees (the scripted plan run on the perceived scene), "
        "reacts to each new phase after its reaction time, and corrects in closed loop on its "
        "delayed view with an efference copy of what it commanded since. Only the hands "
        "differ: keys, SpaceMouse deflection, or a hand through the real OAT pipeline (on the "
        "uncalibrated 300 px focal guess; the operator's camera has 500 px).\n\n"
        f"{model_markdown()}\n\n"
        "**What it can tell:** how the interfaces compare for one and the same imperfect, "
        "closed-loop operator: the cost of one key at a time at fixed steps, of a "
        "rate-controlled device with a proportional zone, and of the OAT pipeline's estimation "
        "errors and relative clutch mapping (with a wrong focal) under visual delay. "
        "**What it cannot tell:** how people compare. People learn an interface over trials, "
        "hesitate, press several keys at once, move in discrete sub-movements rather than "
        "re-deciding every 33 ms, tire, and differ from each other; the perception and "
        "reaction figures are round values from the visual-reaction literature (~0.2-0.3 s), "
        "not measured on our live view, and the SpaceMouse speeds and key steps are robosuite's "
        "settings rather than the paper's. The ranking depends on these constants; treat the "
        "table as a consistency check of the interfaces, not as a user study.\n\n"
        "Paper (real robot, 10 trials by people): OAT and SpaceMouse both clearly faster than "
        "the keyboard; SpaceMouse slightly ahead on pick-and-place, OAT comparable on take-knife "
        "and stack.\n"
    )


SECTIONS = (
    "env",
    "bimanual",
    "mediapipe",
    "latency",
    "loop",
    "accuracy",
    "operator",
    "completion",
    "il",
)
# results kept as files written by their own commands (they need more than this machine's
# default set-up or time): dex-retargeting side by side (its own venv), the new hands' expert
# table, the Ray scaling run, the SIGKILL and soak runs
RESULT_FILES = ("dex_retargeting.md", "hands_experts.md", "scaling.md", "durability.md")


def _marked(name: str, body: str) -> str:
    return f"<!-- section: {name} -->\n{body}\n<!-- /section: {name} -->\n"


def _replace_sections(out: Path, sections: list, stamp: str) -> int:
    """Rerun `sections` and replace them, dated, in the page `out` (which must exist). The page
    is read again just before writing, so sections rerun meanwhile by another run survive."""
    if not out.is_file():
        raise SystemExit(f"report: --only needs an existing {out}; run without --only first")

    def markers(name: str) -> tuple[str, str]:
        return f"<!-- section: {name} -->", f"<!-- /section: {name} -->"

    page = out.read_text()
    for name, _ in sections:
        start, end = markers(name)
        if page.find(start) < 0 or page.find(end) < page.find(start):
            raise SystemExit(
                f"report: {out} has no '{start}' ... '{end}' markers; regenerate it whole "
                "(make bench)"
            )
    bodies = {}
    for name, fn in sections:
        t0 = time.perf_counter()
        print(f"[report] {name} ...", file=sys.stderr, flush=True)
        bodies[name] = (
            fn().strip() + f"\n\n*(section regenerated alone on {stamp}: `--only {name}`)*"
        )
        print(f"[report] {name} done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    page = out.read_text()
    for name, body in bodies.items():
        start, end = markers(name)
        i, j = page.find(start), page.find(end)
        page = page[:i] + _marked(name, body).rstrip("\n") + page[j + len(end) :]
    out.write_text(page)
    print(f"wrote {out} ({', '.join(bodies)})", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer samples (smoke run)")
    p.add_argument("--out", type=Path, default=HERE / "README.md")
    p.add_argument("--only", help=f"comma-separated sections to rerun, of: {','.join(SECTIONS)}")
    a = p.parse_args(argv)
    only = [x.strip() for x in a.only.split(",") if x.strip()] if a.only else list(SECTIONS)
    unknown = sorted(set(only) - set(SECTIONS))
    if unknown:
        raise SystemExit(f"report: unknown section(s) {unknown}; valid: {list(SECTIONS)}")
    from benchmarks import (
        bench_accuracy,
        bench_bimanual,
        bench_envs,
        bench_latency,
        bench_loop,
        bench_mediapipe,
        bench_operator,
    )

    n = 60 if a.quick else 300
    seeds = 3 if a.quick else 20
    sections = [
        (
            "env",
            lambda: "\n\n".join(
                [
                    bench_envs.step_markdown(rounds=2 if a.quick else 5),
                    bench_envs.render_markdown(),
                    bench_envs.compare_markdown(rounds=1 if a.quick else 2),
                    bench_envs.speed_markdown(),
                    bench_envs.expert_markdown(seeds),
                ]
            ),
        ),
        ("bimanual", lambda: bench_bimanual.section(seeds=seeds, ik_steps=n)),
        ("mediapipe", lambda: bench_mediapipe.markdown_section(frames=n)),
        ("latency", lambda: bench_latency.markdown_section(frames=n)),
        ("loop", lambda: bench_loop.markdown_section(frames=n)),
        ("accuracy", lambda: bench_accuracy.markdown_section(images=n)),
        ("operator", lambda: bench_operator.section(seeds=seeds)),
        ("completion", lambda: _completion_time(1 if a.quick else 10)),
    ]
    from benchmarks.il import table

    sections.append(("il", table.markdown))  # the runs' JSONs: nothing is rerun
    stamp = time.strftime("%Y-%m-%d")
    if a.only:
        return _replace_sections(a.out, [(n, fn) for n, fn in sections if n in only], stamp)
    for name in RESULT_FILES:
        f = HERE / "results" / name
        if f.is_file():
            sections.append((f"file:{name}", lambda f=f: f.read_text()))
    bodies = [
        (
            "header",
            "# Benchmarks\n\n"
            f"Regenerated by `make bench` (`uv run python -m benchmarks.report`) on {stamp}, "
            f"machine: {machine()}. Timings on a shared machine vary run to run; medians are "
            "reported.",
        )
    ]
    for name, fn in sections:
        t0 = time.perf_counter()
        print(f"[report] {name} ...", file=sys.stderr, flush=True)
        bodies.append((name, fn().strip()))
        print(f"[report] {name} done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    page = a.out.read_text() if a.out.is_file() else ""
    a.out.write_text(merge_page(page, bodies))
    print(f"wrote {a.out}", file=sys.stderr)
    return 0


def merge_page(page: str, bodies: list[tuple[str, str]]) -> str:
    """`page` with each (name, body) put between its section markers: in place where the page
    has them, appended at the end where not. Everything outside the markers is kept as it was."""
    for name, body in bodies:
        start, end = f"<!-- section: {name} -->", f"<!-- /section: {name} -->"
        i = page.find(start)
        j = page.find(end, i + 1) if i >= 0 else -1
        block = _marked(name, body).rstrip("\n")
        if i >= 0 and j >= 0:
            page = page[:i] + block + page[j + len(end) :]
        else:
            page = (page.rstrip("\n") + "\n\n" if page.strip() else "") + block + "\n"
    return page


if __name__ == "__main__":
    sys.exit(main())

"""`collect bench`: every task x interface cell runs its trials and the JSON/PNG are written."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from collect.bench import ROW_KEYS
from oat_envs.tasks.stack import CUBE_A_HALF, CUBE_B_HALF
from oat_envs.tasks.take_knife import HANDLE_HALF

REPO = Path(__file__).resolve().parents[2]


def assert_a_rests_on_b(a: np.ndarray, b: np.ndarray) -> None:
    """Cube A (x y z qw qx qy qz) resting flat on cube B, B flat on the table: A's centre over
    B's top face (in B's frame), A's bottom on B's top, B's bottom on the table (z = 0)."""
    from mink.lie import SO3

    ra = SO3(a[3:] / np.linalg.norm(a[3:])).as_matrix()
    rb = SO3(b[3:] / np.linalg.norm(b[3:])).as_matrix()
    local = rb.T @ (a[:3] - b[:3])  # A's centre in B's frame
    assert np.all(np.abs(local[:2]) < CUBE_B_HALF), local  # over B's top face
    assert abs(local[2] - (CUBE_A_HALF + CUBE_B_HALF)) < 2e-3, local  # on it, 2 mm contact
    assert abs(b[2] - CUBE_B_HALF) < 2e-3, b  # B on the table
    for r in (ra, rb):  # both flat: a face axis vertical within 5 degrees
        assert np.max(np.abs(r[2])) > np.cos(np.radians(5)), r


def test_bench_writes_one_row_per_cell_with_the_schema(tmp_path: Path):
    out = tmp_path / "ct.json"
    cmd = [sys.executable, "-m", "collect", "bench", "--trials", "1", "--tasks", "stack,take-knife",
           "--out", str(out)]  # fmt: skip
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = json.loads(out.read_text())
    cells = {(row["task"], row["interface"]) for row in rows}
    assert cells == {
        (t, i) for t in ("stack", "take-knife") for i in ("keyboard", "spacemouse", "oat")
    }
    for row in rows:
        assert set(ROW_KEYS) <= set(row)
        assert row["trials"] == 1 and row["robot"] == "ur5e_2f85"
        assert row["operator"] == "simulated"
        assert 0.0 <= row["success_rate"] <= 1.0
        assert len(row["times_s"]) == round(row["success_rate"] * row["trials"])
        if row["success_rate"] > 0:
            assert row["time_q1_s"] <= row["time_median_s"] <= row["time_q3_s"]
            assert 0 < row["time_median_s"] < 60
        else:
            assert np.isnan(row["time_median_s"])
        trials = row["trial_results"]
        assert [t["seed"] for t in trials] == [0]
        assert [t["time_s"] for t in trials if t["success"]] == row["times_s"]
        assert np.mean([t["success"] for t in trials]) == row["success_rate"]
    # A floor the simulated operators must reach: seed 0 of take-knife and of stack succeeds
    # for every interface (benchmarks/results/completion_time.json: 10/10 and 9/9/8 of 10).
    for task in ("take-knife", "stack"):
        rate = {row["interface"]: row["success_rate"] for row in rows if row["task"] == task}
        assert rate == {"keyboard": 1.0, "spacemouse": 1.0, "oat": 1.0}, (task, rate)
    # Each success against the final MuJoCo state the row carries, not the task's predicate.
    for row in rows:
        for trial in row["trial_results"]:
            objects = {k: np.array(v) for k, v in trial["objects"].items()}
            if row["task"] == "stack":
                assert_a_rests_on_b(objects["cube_a"], objects["cube_b"])
            else:  # the knife held up, 10 cm above its resting height
                assert objects["knife"][2] - HANDLE_HALF[2] >= 0.10, objects["knife"]
    png = out.with_suffix(".png")
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bench_rejects_unknown_names(tmp_path: Path):
    cmd = [
        sys.executable,
        "-m",
        "collect",
        "bench",
        "--tasks",
        "juggle",
        "--out",
        str(tmp_path / "x"),
    ]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "valid" in r.stderr


def test_bench_refuses_a_two_arm_task_in_one_line(tmp_path: Path):
    cmd = [sys.executable, "-m", "collect", "bench", "--task", "handover"]
    cmd += ["--out", str(tmp_path / "x")]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    lines = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(lines) == 1, r.stderr
    assert "handover has two arms" in lines[0] and "bench_bimanual" in lines[0]
    assert not (tmp_path / "x").exists()


def test_a_bench_success_is_the_knife_held_up_in_the_final_state():
    """The trial's success flag against an independent check of the final MuJoCo state: the
    knife's free-joint height >= 10 cm above its resting height and a gripper geom in contact
    with its handle (read from `data.contact`, not the task's predicate)."""
    from collect.bench import make_interface, run_trial
    from collect.operators import OperatorModel
    from collect.session import make_env

    env = make_env("take-knife", "ur5e_2f85", ("front",), None, obs_type="state")
    try:
        u = env.unwrapped
        interface = make_interface("spacemouse", "simulated", env, model=OperatorModel())
        ok, t = run_trial(env, interface, seed=0)
        m, d = u.model, u.data
        b = m.body("knife")
        lift = d.qpos[m.jnt_qposadr[b.jntadr[0]] + 2] - HANDLE_HALF[2]  # free joint: x y z quat
        knife = {m.geom("knife_handle").id, m.geom("knife_blade").id}
        touching = set()  # bodies in contact with the knife
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            if (g1 in knife) != (g2 in knife):
                other = g2 if g1 in knife else g1
                touching.add(m.body(int(m.geom_bodyid[other])).name)
        assert ok and 0 < t < 15.0
        # held up: >= 10 cm, touched only by the gripper's pads (nothing else, not the table)
        assert lift >= 0.10 and touching and all("pad" in n for n in touching), (lift, touching)
    finally:
        env.close()

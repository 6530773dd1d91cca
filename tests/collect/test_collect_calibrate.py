"""`collect --calibrate` on a replay with known intrinsics (`hand_script.CAMERA`, 500 px) started
from the uncalibrated 300 px guess: a hand turning in front of the camera gives the true focal,
which the session then uses and writes to oat_settings.json; an open hand held still facing the
camera, seen with a detector's noise, does not determine it (the depth-focal ambiguity), and
the documented refusal keeps the guess."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hand_script import CAMERA, HOME, PALM_TO_CAMERA, write_replay
from mink.lie import SO3

from collect.__main__ import main as collect_main
from oat_teleop.types import CameraIntrinsics

GUESS = CameraIntrinsics.default_guess(640, 480)  # 300 px, 40 % below the truth


def _collect(tmp_path: Path, replay: Path) -> dict:
    guess = tmp_path / "guess.json"
    guess.write_text(json.dumps(GUESS.to_dict()))
    root = tmp_path / "ds"
    argv = ["--task", "pick-place", "--source", f"replay:{replay}", "--intrinsics", str(guess)]
    argv += ["--calibrate", "--episodes", "1", "--max-steps", "40", "--keep-failed"]
    argv += ["--root", str(root), "--view", "none", "--quiet", "--no-detector-thread"]
    argv += ["--cameras", "front", "--camera-size", "32x32"]
    assert collect_main(argv) == 0
    return json.loads((root / "oat_settings.json").read_text())["sessions"][-1]


def test_a_turning_hand_calibrates_the_focal_and_the_session_uses_it(tmp_path: Path, capsys):
    n = 60
    k = np.arange(n)
    turn = np.stack([0.5 * np.sin(2 * np.pi * k / 30), 0.5 * np.cos(2 * np.pi * k / 30), 0 * k], 1)
    rotations = np.array([SO3.exp(w).as_matrix() @ PALM_TO_CAMERA for w in turn])
    wrists = HOME + np.outer(np.sin(np.pi * k / n), [0.03, -0.02, -0.08])  # 0.37-0.45 m deep
    settings = _collect(tmp_path, write_replay(tmp_path / "turn.jsonl", wrists, 0.3, rotations))
    cal = settings["calibration"]
    assert cal["observable"], cal
    assert abs(cal["focal_px"] - CAMERA.fx) / CAMERA.fx < 0.01, cal  # the guess is 40 % off
    assert settings["intrinsics"]["fx"] == settings["intrinsics"]["fy"] == cal["focal_px"]
    assert "self-calibration: f = " in capsys.readouterr().err


def test_a_still_flat_hand_facing_the_camera_is_refused_and_the_guess_kept(tmp_path, capsys):
    wrists = np.repeat(HOME[None], 60, axis=0)
    # i.i.d. 2 px, 5 mm: within MediaPipe's errors (ErrorModel: 1.5 px jitter + 4.5 px bias,
    # 2 mm + 5 mm shape); exact landmarks would determine f even here
    replay = write_replay(tmp_path / "flat.jsonl", wrists, closure=0.0, noise=(2.0, 5e-3))
    settings = _collect(tmp_path, replay)
    cal = settings["calibration"]
    assert not cal["observable"], cal
    assert settings["intrinsics"] == GUESS.to_dict()
    err = capsys.readouterr().err
    assert "the focal length is poorly observable from these frames" in err
    assert "keeping the current intrinsics" in err

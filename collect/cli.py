"""`collect --task <task>`: record teleoperated demonstrations as a LeRobot dataset.

    operator ─▶ interface (oat | keyboard | spacemouse) ─action─▶ env.step (mink IK inside)
                                       │                                │
                                       └──── human signal ──────────────┴─▶ EpisodeRecorder

`run` is LeRobot's `record`: it sets up the env, the interface, the dataset and the live view
and loops over episodes; each episode is `collect.loop.run_episode` (the `record_loop`), with
this module's step hook for the live view, the keys, the progress bar and the signals.

An episode ends when success has held for `--success-hold` seconds, at the env's time limit,
or on the operator's save key; only successful episodes are kept unless `--keep-failed`.
Ctrl-C or SIGTERM drops the episode in progress and leaves a loadable dataset with every
episode finished before it.
"""

from __future__ import annotations

import argparse
import errno
import json
import logging
import signal
import sys
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from collect.help_format import HelpFormatter

# The env, the interfaces and the loop import MuJoCo, which reads MUJOCO_GL on import: they
# are imported inside the functions, after main() has chosen the GL backend.

log = logging.getLogger("collect")


INTERFACES = ("oat", "keyboard", "spacemouse", "expert")
OAT_KEYS = "space clutch  enter save  backspace discard  n reset  q quit"
ARM_CLUTCH_KEYS = ("1", "2")  # two arms: each arm's own clutch (arm0: right hand, arm1: left)
EPISODE_KEYS = "enter save  backspace discard  n reset  q quit"
# Keys the loop itself reads from the live view; the others (motion, the keyboard interface's
# gripper `space`) stay queued for the interface.
LOOP_KEYS = ("return", "backspace", "n", "q", "escape")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM, raised by the loop itself so that the same clean-up runs."""


class _StopRequest:
    """Signal handler that only records the request: raising inside the handler could land in
    the middle of a native call (MuJoCo's EGL, the video encoder) and turn into another error.
    The loop checks `signum` after every step; a second signal stops at once."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum: int, _frame: Any) -> None:
        if self.signum is not None:
            raise Interrupted(f"{signal.Signals(signum).name} again")
        self.signum = signum

    def check(self) -> None:
        if self.signum is not None:
            raise Interrupted(signal.Signals(self.signum).name)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="collect",
        description=(
            "Teleoperate a simulated robot with OAT (one RGB camera), a keyboard or a "
            "SpaceMouse, and record the episodes as a LeRobot dataset. With no webcam the "
            "synthetic operator (a simulated human hand in front of a virtual camera, going "
            "through the same OAT pipeline) does the demonstrations. "
            "`collect bench --help` runs the task-completion-time benchmark; `collect merge "
            "--help` merges datasets from several stations."
        ),
        formatter_class=HelpFormatter,
    )
    import oat_envs  # the task names (registers the envs)

    p.add_argument(
        "--task", choices=sorted(oat_envs.TASKS.slugs), default="stack", help="the task to record"
    )
    p.add_argument(
        "--robot",
        default=None,
        help="robot name (see oat_envs.ROBOTS; for a two-arm task oat_envs.BIMANUAL_ROBOTS); "
        "default: ur5e_2f85, or bimanual_ur5e_2f85 for a two-arm task",
    )
    p.add_argument(
        "--source",
        default="auto",
        help="hand source for --interface oat: auto (the webcam if one opens, else the "
        "synthetic operator), webcam[:N], video:PATH, replay:PATH, images:DIR or synthetic. "
        "For --interface keyboard / spacemouse: auto (the device, a person at it) or "
        "synthetic (the simulated operator of `collect bench` on the simulated device: "
        "demonstrations from the keyboard / SpaceMouse operator model, no person)",
    )
    p.add_argument(
        "--interface",
        choices=INTERFACES,
        default="oat",
        help="control interface (expert: the task's scripted expert drives the env directly, "
        "no person and no OAT pipeline; the clean-data control for imitation learning)",
    )
    p.add_argument("--episodes", type=int, default=3, help="episodes to keep")
    p.add_argument(
        "--max-attempts",
        type=int,
        default=None,
        help="stop after this many attempts even if fewer episodes were kept "
        "(default: 3 x --episodes)",
    )
    p.add_argument(
        "--root", type=Path, default=None, help="dataset folder (default datasets/<name>)"
    )
    p.add_argument(
        "--repo-id", default=None, help="dataset repo id (default local/oat_<task>_<robot>)"
    )
    p.add_argument("--fps", type=int, default=30, help="control and recording rate [Hz]")
    p.add_argument(
        "--cameras",
        default=None,
        help="comma-separated simulation cameras to record (default: front,wrist; for a "
        "two-arm task front,arm0_wrist,arm1_wrist)",
    )
    p.add_argument(
        "--camera-size",
        default=None,
        help="HxW of the recorded cameras (env default; at least 32x32, the encoder's minimum)",
    )
    p.add_argument(
        "--vcodec",
        choices=("libsvtav1", "h264"),
        default="libsvtav1",
        help="video codec of the recorded cameras (LeRobot's RGBEncoderConfig; libsvtav1 = "
        "AV1, LeRobot's default; h264 costs less CPU, at lower quality: benchmarks/README.md; "
        "--resume keeps the dataset's own)",
    )
    p.add_argument(
        "--encoder-threads",
        type=int,
        default=0,
        help="threads per camera encoder (LeRobot's encoder_threads; 0, the default: the "
        "codec's own choice)",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        default=None,
        help="end an episode after this many env steps (default: the env's time limit)",
    )
    p.add_argument("--resume", action="store_true", help="append to an existing dataset at --root")
    p.add_argument(
        "--keep-failed",
        action="store_true",
        help="keep failed episodes too (their next.success stays False; see oat_episodes.jsonl)",
    )
    p.add_argument("--intrinsics", type=Path, default=None, help="camera intrinsics JSON file")
    p.add_argument(
        "--calibrate",
        action="store_true",
        help="self-calibrate the focal length from the first second of hand frames (OAT III-D), "
        "starting from --intrinsics or the default guess; used only if it is observable",
    )
    p.add_argument(
        "--record-stream",
        type=Path,
        default=None,
        help="also write the hand stream (landmarks per frame) to this file in the replay "
        "format; `--source replay:FILE` re-runs it through the pipeline",
    )
    p.add_argument(
        "--camera-placement",
        choices=("below", "front"),
        default="below",
        help="where the operator's camera is: below the hand looking up (the paper's "
        "recommendation) or in front of the operator (a laptop webcam)",
    )
    p.add_argument(
        "--hand",
        choices=("right", "left", "any"),
        default="right",
        help="the operator's hand to follow (any: the most confident). A left hand drives the "
        "robot hand as its mirror image (thumb to thumb; wrist motion is not mirrored)",
    )
    p.add_argument(
        "--wrist-refit",
        action="store_true",
        help="refit MediaPipe's 3D hand to its 2D landmarks before the wrist solve "
        "(oat_teleop.refit; ~3x lower wrist error on the realistic synthetic detector)",
    )
    p.add_argument(
        "--hand-length",
        type=float,
        default=None,
        help="the operator's hand, wrist to middle fingertip [m] (for --wrist-refit, whose "
        "depth scales with it; default: the hand model's adult average, 0.187 m)",
    )
    p.add_argument(
        "--hand-model",
        choices=("full", "lite"),
        default="full",
        help="MediaPipe's landmark model (lite: faster, see benchmarks/README.md)",
    )
    p.add_argument(
        "--detector-thread",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="run the camera/video and MediaPipe in their own thread, overlapping the "
        "simulation and recording (the loop runs at the slower stage's rate)",
    )
    p.add_argument(
        "--mirrored",
        action="store_true",
        help="the camera delivers selfie-mirrored images (undone before the hand is read)",
    )
    p.add_argument(
        "--scale", type=float, default=2.5, help="robot metres per hand metre (clutch mapping)"
    )
    p.add_argument(
        "--success-hold", type=float, default=1 / 3, help="success must hold this long [s]"
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the first episode (default 0; with --resume, after the last one recorded)",
    )
    p.add_argument(
        "--view",
        choices=("auto", "window", "none"),
        default="auto",
        help="live view window (auto: when a display exists)",
    )
    p.add_argument(
        "--realtime",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="pace the loop at --fps (default: on for a person, off for the synthetic operator)",
    )
    p.add_argument(
        "--screenshot",
        type=Path,
        default=None,
        help="save a PNG of the live view 2 s into the first episode (for docs and bug reports)",
    )
    p.add_argument(
        "--operator",
        default=None,
        help="station / operator id, saved with every episode (oat_episodes.jsonl) so that "
        "`collect merge` keeps each episode's provenance",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="collect with N parallel workers on Ray (synthetic operator only; needs the "
        "`distributed` extra): the kept episodes are the same as one process would keep",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="with --workers: a running Ray cluster, HOST:PORT of its head (as `ray start "
        "--head` prints it) or auto, instead of a local Ray instance; --root must be on "
        "storage every node sees",
    )
    p.add_argument("--push-to-hub", action="store_true", help="push the dataset when done")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


@dataclass
class EpisodeResult:
    index: int
    seed: int
    success: bool
    kept: bool
    frames: int
    duration_s: float
    reason: str
    extra: dict = field(default_factory=dict)


# The smallest frame (H, W) that LeRobot's AV1 encoder (libsvtav1) takes on every aspect ratio.
# Below it the encoder kills the process (SIGFPE at 16x16 and 64x16; SIGSEGV at 8x200 and 24x128),
# with no message. Measured with PyAV on 2026-12-21; tests/collect/test_durability.py re-checks
# both sides of the bound against the encoder itself.
MIN_CAMERA_HW = (32, 32)


def _parse_size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        h, w = (int(v) for v in text.lower().split("x"))
    except ValueError as e:
        raise SystemExit(f"--camera-size must look like 96x128 (HxW), got {text!r}") from e
    return h, w


def validate_args(args: argparse.Namespace) -> None:
    """Every argument error, found before anything (env, source, dataset folder) is created."""
    import oat_envs

    def bad(msg: str) -> None:
        raise SystemExit(f"collect: error: {msg}")

    n_arms = oat_envs.TASKS.resolve(args.task).n_arms
    robots = oat_envs.ROBOTS if n_arms == 1 else oat_envs.BIMANUAL_ROBOTS
    if args.robot is None:
        args.robot = oat_envs.DEFAULT_ROBOT if n_arms == 1 else oat_envs.DEFAULT_BIMANUAL_ROBOT
    if args.cameras is None:
        args.cameras = "front,wrist" if n_arms == 1 else "front,arm0_wrist,arm1_wrist"
    if n_arms > 1:
        _check_two_hand_args(args, bad)
    if args.fps <= 0:
        bad(f"--fps must be a positive rate in Hz, got {args.fps}")
    if args.episodes < 1:
        bad(f"--episodes must be at least 1, got {args.episodes}")
    if args.max_attempts is not None and args.max_attempts < 1:
        bad(f"--max-attempts must be at least 1, got {args.max_attempts}")
    if args.max_steps is not None and args.max_steps < 1:
        bad(f"--max-steps must be at least 1, got {args.max_steps}")
    if args.scale <= 0:
        bad(f"--scale must be positive, got {args.scale}")
    if args.success_hold < 0:
        bad(f"--success-hold must be >= 0 s, got {args.success_hold}")
    if args.robot not in robots:
        arms = "one-arm" if n_arms == 1 else f"{n_arms}-arm"
        bad(
            f"unknown --robot {args.robot!r} for the {arms} task {args.task}; choose one of "
            f"{', '.join(sorted(robots))}"
        )
    size = _parse_size(args.camera_size)
    if size is not None and min(size) <= 0:
        bad(f"--camera-size must be positive, got {args.camera_size!r}")
    if size is not None and (size[0] < MIN_CAMERA_HW[0] or size[1] < MIN_CAMERA_HW[1]):
        bad(
            f"--camera-size {args.camera_size} is too small for the AV1 video encoder "
            f"(it crashes on frames under {MIN_CAMERA_HW[0]}x{MIN_CAMERA_HW[1]} HxW); "
            f"give at least {MIN_CAMERA_HW[0]}x{MIN_CAMERA_HW[1]}"
        )
    if args.encoder_threads < 0:
        bad(f"--encoder-threads must be >= 0 (0: the codec's default), got {args.encoder_threads}")
    if not [c for c in args.cameras.split(",") if c.strip()]:
        bad("--cameras names no camera; give e.g. front,wrist")
    if args.intrinsics is not None:
        from collect.session import load_intrinsics

        try:
            load_intrinsics(args.intrinsics)
        except (OSError, ValueError) as e:
            bad(str(e))
    if args.interface in ("keyboard", "spacemouse") and args.source not in ("auto", "synthetic"):
        bad(
            f"--interface {args.interface} takes --source auto (the device) or synthetic (the "
            f"simulated operator), not {args.source!r}; hand sources are for --interface oat"
        )
    kind, _, arg = args.source.partition(":")
    if kind in ("video", "replay") and not Path(arg).is_file():
        bad(f"--source {args.source}: no such file {arg!r}")
    if kind == "images" and not Path(arg).is_dir():
        bad(f"--source {args.source}: no such folder {arg!r}")


def _check_two_hand_args(args: argparse.Namespace, bad: Any) -> None:
    """What a two-arm task cannot record yet: it needs both hands, each through its own OAT
    pipeline, from the two-handed synthetic operator or a camera that sees both."""
    if args.interface != "oat":
        bad(
            f"--task {args.task} has two arms: --interface {args.interface} drives one arm; "
            "use --interface oat (both hands, from a camera or the synthetic operator)"
        )
    kind = args.source.partition(":")[0]
    if kind not in ("auto", "synthetic", "webcam", "video", "images"):
        bad(
            f"--task {args.task} has two arms: --source {args.source} gives one hand's stream; "
            "use a camera (webcam[:N], video:PATH, images:DIR) or --source synthetic"
        )
    one_hand = {
        "--calibrate": args.calibrate,
        "--record-stream": args.record_stream is not None,
        "--wrist-refit": args.wrist_refit,
        "--hand-length": args.hand_length is not None,
    }
    if kind == "synthetic":
        one_hand["--intrinsics"] = args.intrinsics is not None
    given = [k for k, v in one_hand.items() if v]
    if given:
        bad(
            f"--task {args.task} has two arms: {', '.join(given)} is for one hand's pipeline "
            "and not supported with two hands yet; drop it"
        )


def run(args: argparse.Namespace, seeds: list[int] | None = None) -> list[EpisodeResult]:
    """Record; returns one result per attempted episode. With `seeds`, attempt exactly those
    seeds in that order (stopping early only once --episodes are kept): what a Ray worker
    (collect/distributed.py) runs on its part of the seed list."""
    from collect.interfaces import StreamEnded
    from collect.loop import DISCARD, SAVE, StepView, run_episode
    from collect.recorder import DatasetSpec, EpisodeRecorder, VideoEncoding, check_root
    from collect.session import build_interface, make_env

    validate_args(args)
    name = dataset_name(args)
    root = dataset_root(args)
    repo_id = args.repo_id or f"local/{name}"
    check_root(root, args.resume)  # fail before anything is started

    cameras = tuple(c.strip() for c in args.cameras.split(",") if c.strip())
    env = make_env(
        args.task, args.robot, cameras, _parse_size(args.camera_size), max_steps=args.max_steps
    )
    results: list[EpisodeResult] = []
    recorder = view = interface = None
    stop = _StopRequest()
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        view = _open_view(args)
        if len(env.unwrapped.layout.arms) > 1:
            from collect.two_hand_interface import build_two_hand_interface

            interface, realtime = build_two_hand_interface(args, env)
        else:
            interface, realtime = build_interface(args, env, view)
        spec = DatasetSpec.from_env(env, args.fps)
        settings = {
            "task": args.task,
            "robot": args.robot,
            "fps": args.fps,
            "success_hold_s": args.success_hold,
            "argv": sys.argv[1:],
            "operator": args.operator,
            **interface.settings(),
            "versions": _versions(),
        }
        video = VideoEncoding(args.vcodec, threads=args.encoder_threads or None)
        settings["video"] = video.to_dict()
        recorder = EpisodeRecorder(
            root, repo_id, spec, resume=args.resume, settings=settings, video=video
        )
        episodes_log = Path(root) / "oat_episodes.jsonl"
        first_seed = args.seed if args.seed is not None else _next_seed(episodes_log)
        first_index = len(_logged(episodes_log))  # --resume continues the log's numbering
        hold_steps = max(1, round(args.success_hold * args.fps))
        max_attempts = args.max_attempts or 3 * args.episodes
        if seeds is not None:
            max_attempts = min(max_attempts, len(seeds))
        bar = _progress(args, total=args.episodes)
        kept = 0
        attempt = 0
        loop_dt: deque[float] = deque(maxlen=120)

        def on_step(v: StepView) -> set[str]:
            """After each step: signals, the live view and its keys, the progress bar."""
            stop.check()
            events: set[str] = set()
            if view is not None:
                clutch = ("space",) if hasattr(interface, "toggle_clutch") else ()
                if hasattr(interface, "toggle_arm_clutch"):
                    clutch += ARM_CLUTCH_KEYS
                keys = view.take_key_presses(LOOP_KEYS + clutch)
                _update_view(
                    view, interface, v.step, v.obs, args, kept, v.steps, v.success, loop_dt
                )
                if args.screenshot is not None and attempt == 1 and v.steps == 2 * args.fps:
                    view.screenshot(str(args.screenshot))
                if view.quit_requested or "q" in keys or "escape" in keys:
                    raise KeyboardInterrupt("quit from the live view")
                if "space" in keys and hasattr(interface, "toggle_clutch"):
                    interface.toggle_clutch()
                for arm, key in enumerate(ARM_CLUTCH_KEYS):
                    if key in keys and hasattr(interface, "toggle_arm_clutch"):
                        interface.toggle_arm_clutch(arm)
                if "return" in keys:
                    events.add(SAVE)
                if "backspace" in keys or "n" in keys:
                    events.add(DISCARD)
            if bar is not None and v.steps % 15 == 0:
                status = _status(kept, args.episodes, v.steps / args.fps, v.success, loop_dt)
                bar.set_postfix_str(status)
            return events

        while kept < args.episodes and attempt < max_attempts:
            seed = first_seed + attempt if seeds is None else seeds[attempt]
            attempt += 1
            out = run_episode(
                env,
                interface,
                seed,
                hold_steps=hold_steps,
                recorder=recorder,
                on_step=on_step,
                fps=args.fps if realtime else None,
                loop_dt=loop_dt,
            )
            steps, reason, ok = out.steps, out.reason, out.success
            keep = (ok or args.keep_failed) and not out.discarded and steps > 0
            duration = steps / args.fps
            if bar is not None:  # the episode's final state, not the last periodic one
                status = _status(kept, args.episodes, duration, ok, loop_dt)
                bar.set_postfix_str(status, refresh=not keep)
            if keep:
                recorder.save_episode()
                kept += 1
                if bar is not None:
                    bar.update(1)
            else:
                recorder.discard_episode()
            if (
                getattr(interface, "calibration", None) is not None
                and "calibration" not in settings
            ):
                # --calibrate finished in this episode: the intrinsics the episodes now use
                settings = {**settings, **interface.settings()}
                recorder.write_settings(settings, replace_last=True)
            res = EpisodeResult(first_index + attempt - 1, seed, ok, keep, steps, duration, reason)
            results.append(res)
            with episodes_log.open("a") as f:
                f.write(json.dumps({**res.__dict__, "operator": args.operator}) + "\n")
            log.info(
                "episode %d (seed %d): %s after %.1f s, %s",
                res.index,
                seed,
                reason,
                duration,
                "kept" if keep else "dropped",
            )
            if out.ended is not None:  # a camera lost, the end of a video or replay
                print(f"\ncollect: {out.ended}; finishing the dataset", file=sys.stderr)
                break
        if bar is not None:
            bar.close()
        hz = 1.0 / float(np.mean(loop_dt)) if loop_dt else float("nan")
        print(
            f"collect: kept {kept}/{attempt} episodes of {args.task} in {root} (loop {hz:.1f} Hz)",
            file=sys.stderr,
        )
        if kept < args.episodes:
            print(
                f"collect: only {kept} of {args.episodes} episodes succeeded in {attempt} attempts",
                file=sys.stderr,
            )
    except KeyboardInterrupt as e:
        print(f"\ncollect: interrupted ({e or 'Ctrl-C'}); finishing the dataset", file=sys.stderr)
    except StreamEnded as e:
        # A camera lost mid-stream, or the end of a video/replay: a normal way to stop.
        print(f"\ncollect: {e}; finishing the dataset", file=sys.stderr)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if recorder is not None:
            recorder.close()
        if view is not None:
            view.close()
        if interface is not None and hasattr(interface, "close"):
            interface.close()
        env.close()
    if args.push_to_hub and recorder is not None and recorder.episodes_saved:
        from collect.recorder import push_to_hub

        push_to_hub(recorder.dataset.repo_id, recorder.root)
    return results


def _logged(episodes_log: Path) -> list[dict]:
    if not episodes_log.is_file():
        return []
    return [json.loads(line) for line in episodes_log.read_text().splitlines() if line]


def _next_seed(episodes_log: Path) -> int:
    """0 for a new dataset; after a resume, one past the last seed recorded (no repeats)."""
    return max((e["seed"] for e in _logged(episodes_log)), default=-1) + 1


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for pkg in ("oat-teleop", "lerobot", "mujoco", "mink", "mediapipe", "gymnasium"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def _open_view(args: argparse.Namespace):
    from collect.live_view import LiveView, display_available

    if args.view == "none" or (args.view == "auto" and not display_available()):
        return None
    try:
        return LiveView(title=f"OAT teleop — {args.task}")
    except Exception as e:
        if args.view == "window":
            raise SystemExit(f"--view window: could not open a window ({e})") from e
        log.warning("no live view (%s); continuing headless", e)
        return None


def _progress(args: argparse.Namespace, total: int):
    if args.quiet:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"collect {args.task}", unit="ep", dynamic_ncols=True)


def _status(kept: int, total: int, t: float, success: bool, loop_dt: deque) -> str:
    hz = 1.0 / float(np.mean(loop_dt)) if loop_dt else 0.0
    return f"ep {kept + 1}/{total} t={t:4.1f}s success={'yes' if success else 'no'} {hz:4.1f} Hz"


def _update_view(view, interface, step, obs, args, kept, steps, success, loop_dt) -> None:
    src = getattr(interface, "source", None)
    image = getattr(src, "last_image", None)
    pixels = obs.get("pixels", {})
    sim = pixels.get("front")
    insets = [(name, im) for name, im in pixels.items() if "wrist" in name]
    status = _status(kept, args.episodes, steps / args.fps, success, loop_dt)
    if hasattr(interface, "toggle_clutch"):  # OAT: the clutch state and its key
        status += f" | {'ENGAGED' if step.engaged else 'clutch open'} | {OAT_KEYS}"
        if hasattr(interface, "toggle_arm_clutch"):  # two arms: per arm, and its keys
            arms = " ".join(
                f"arm{i} {'on' if h.engaged else 'off'}" for i, h in enumerate(step.hands)
            )
            status += f" | {arms} | {'/'.join(ARM_CLUTCH_KEYS)} arm clutch"
    else:  # a delta device: its own keys, then the episode keys
        device_keys = getattr(getattr(interface, "device", None), "key_help", "")
        status += " | " + "  ".join(k for k in (device_keys, EPISODE_KEYS) if k)
    hands = [(h.frame, h.wrist) for h in step.hands]  # two hands: each with its estimate
    intrinsics = getattr(interface, "intrinsics", None)
    view.update(image, step.frame, step.wrist, intrinsics, sim, status, hands=hands, insets=insets)


def _choose_gl_backend() -> None:
    """EGL when there is no display (unless the user set MUJOCO_GL): MuJoCo's default, GLFW,
    needs an X server and dies with `mujoco.FatalError` without one."""
    import os

    if "MUJOCO_GL" in os.environ or sys.platform != "linux":
        return
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ["MUJOCO_GL"] = "egl"


def _silence_libraries() -> None:
    """--quiet: only warnings and errors, and none of the libraries' progress bars."""
    import os
    import warnings

    os.environ.setdefault("HF_DATASETS_DISABLE_PROGRESS_BARS", "1")
    # LeRobot re-enables the bars after each load; with the variable set, datasets warns.
    warnings.filterwarnings("ignore", message="Cannot enable progress bars")
    os.environ.setdefault("GLOG_minloglevel", "2")  # MediaPipe / LiteRT C++ INFO and W lines
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "3")
    os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")  # "can't open camera by index" probes


_DISK_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def _disk_full(e: BaseException) -> bool:
    """Whether `e` (or what caused it) is a full disk or quota. LeRobot's video encoder thread
    reports its OSError as a RuntimeError carrying only the message ("[Errno 28] ...")."""
    seen: set[int] = set()
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, OSError) and e.errno in _DISK_FULL:
            return True
        if any(f"[Errno {n}]" in str(e) for n in _DISK_FULL):
            return True
        e = e.__cause__ or e.__context__
    return False


def _repair_after_disk_full(root: Path) -> str:
    """Cut the dataset back to its fully written episodes (`collect repair`'s work: the file
    being written when the disk filled is torn, and would keep the dataset from loading);
    the rest of the one-line message: what is on disk and what to do."""
    from collect.repair import RepairError, repair

    if not root.exists():
        return "nothing was kept: free some space and run it again"
    try:
        rep = repair(root)
    except (RepairError, OSError, ValueError) as e:
        return (
            f"the episodes reported kept are on disk but {root} could not be repaired ({e}): "
            f"free some space, then `collect repair {root}` and `collect --resume`"
        )
    if rep.episodes == 0:
        return f"no episode was fully written to {root}: free some space and run it again"
    n = f"{rep.episodes} fully written episode" + ("s" if rep.episodes > 1 else "")
    return f"{root} holds {n} and loads: free some space, then `collect --resume`"


def dataset_name(args: argparse.Namespace) -> str:
    """The dataset's default name, oat_<task>_<robot> (its folder and repo id)."""
    return f"oat_{args.task.replace('-', '_')}_{args.robot}"


def dataset_root(args: argparse.Namespace) -> Path:
    """Where `collect` records: --root, else datasets/<dataset_name>."""
    return Path(args.root or Path("datasets") / dataset_name(args))


def record(args: argparse.Namespace) -> int:
    """`collect` (record) on parsed arguments: the exit status, with a one-line reason on failure.

    The command line's dispatcher (subcommands, `--workers`) is `collect.__main__.main`."""
    full = None
    try:
        results = run(args)
    except (OSError, ValueError, RuntimeError) as e:
        if not _disk_full(e):
            print(f"collect: error: {e}", file=sys.stderr)
            return 2
        full = str(e)
    if full is not None:  # out of the except block: the recorder's frames are released
        after = _repair_after_disk_full(dataset_root(args))
        print(
            f"collect: error: disk full while writing the dataset ({full}); {after}",
            file=sys.stderr,
        )
        return 1
    kept = sum(r.kept for r in results)
    # Non-zero whenever the run did not produce what was asked (the reason is printed above).
    return 0 if kept >= args.episodes else 1

"""Wiring: a task -> its env; a source spec + an interface name + an env -> a ready interface.

This is the one place where the env (its robot, its scripted expert) meets the hand sources
and the OAT pipeline, so a closed-loop source (the synthetic operator) is built and wired to
the env's expert here (`collect.closed_loop`). What a source is — a person at a live camera,
a closed loop, a recording with its own intrinsics — is what its kind declares
(`oat_teleop.sources.SOURCE_KINDS`), never read from the spec's text.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path
from typing import Any

from oat_teleop.types import CameraIntrinsics

log = logging.getLogger("collect")

# The synthetic operator's virtual camera: a 640x480 webcam with a 65 degree horizontal field of
# view (focal 500 px), as a calibrated camera would report it.
VIRTUAL_CAMERA = CameraIntrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)
CALIBRATION_FRAMES = 30  # --calibrate: hand frames (1 s at 30 Hz) before the clutch engages


def load_intrinsics(path: Path) -> CameraIntrinsics:
    try:
        return CameraIntrinsics.from_dict(json.loads(Path(path).read_text()))
    except FileNotFoundError as e:
        raise FileNotFoundError(f"--intrinsics: no such file {path}") from e
    except (KeyError, ValueError, TypeError) as e:
        raise ValueError(
            f"--intrinsics {path}: expected JSON with fx, fy, cx, cy, width, height ({e})"
        ) from e


def make_env(
    task: str,
    robot: str,
    cameras: tuple[str, ...],
    size: tuple[int, int] | None,
    obs_type: str = "pixels_agent_pos",
    max_steps: int | None = None,
):
    """The env of a task (its name or command-line name, `oat_envs.TASKS`) for `robot`;
    `max_steps` overrides the task's time limit (env steps)."""
    import gymnasium as gym

    import oat_envs

    kwargs: dict[str, Any] = {
        "robot": robot,
        "obs_type": obs_type,
        "cameras": cameras,
        "render_mode": "rgb_array",
    }
    if size is not None:
        kwargs["camera_height"], kwargs["camera_width"] = size
    if max_steps is not None:
        kwargs["max_episode_steps"] = max_steps
    return gym.make(oat_envs.TASKS.resolve(task).env_id, **kwargs)


def make_pipeline(
    env: Any, intrinsics: CameraIntrinsics, placement: str, scale: float, **wrist: Any
):
    """The robot's OAT pipeline; `wrist` goes to the WristEstimator (refit, hand_scale)."""
    return robot_pipeline(env.unwrapped.robot, intrinsics, placement, scale, **wrist)


def robot_pipeline(
    robot: Any, intrinsics: CameraIntrinsics, placement: str, scale: float, **wrist: Any
):
    """The OAT pipeline for one arm's `RobotSpec` (its hand model and retargeting config)."""
    from oat_teleop.pipeline import build_pipeline

    return build_pipeline(
        intrinsics,
        robot.hand_model(),
        robot.name,
        ctrl_from_q=robot.hand_ctrl_from_q,
        placement=placement,
        position_scale=scale,
        **wrist,
    )


#: the human grasp (`oat_teleop.hand_model.HUMAN_GRASPS`) the synthetic operator makes per kind
#: of robot hand: a person picks the task's small objects with a dexterous hand by a pinch
#: (thumb to index + middle); a flat hand closing into a fist sweeps them away
HUMAN_GRASP = {
    "parallel_gripper": "power",
    "three_finger": "power",
    "four_finger": "pinch",
    "five_finger": "pinch",
}


def human_pinch(robot: str):
    """The pinch shape (`oat_teleop.hand_model.PinchShape`) the synthetic person makes for
    `robot` (`collect.operators.PINCH_SHAPES`; the default shape for other robots)."""
    from collect.operators import PINCH_SHAPES
    from oat_teleop.hand_model import PinchShape

    return PinchShape(**PINCH_SHAPES.get(robot, {}))


def make_synthetic_operator(
    intrinsics: CameraIntrinsics,
    placement: str,
    scale: float,
    seed: int = 0,
    errors=None,
    operator_model=None,
    handedness: str = "right",
    grasp: str = "power",
    pinch=None,
    **hand: Any,
):
    """The synthetic hand, its correction set by the simulated person's `operator_model`;
    `grasp` is the human grasp it closes its hand in (`HUMAN_GRASP`); `hand` goes to
    `SyntheticOperator` (`home_offset`, `home_depth`: where the hand rests)."""
    from collect.operators import OperatorModel
    from oat_teleop.mapping import base_R_camera_for
    from oat_teleop.sources.synthetic import SyntheticOperator

    model = operator_model or OperatorModel()
    return SyntheticOperator(
        intrinsics,
        camera_R_base=base_R_camera_for(placement).T,
        position_scale=scale,
        handedness=handedness,
        errors=errors,
        feedback_gain=model.correction_gain_per_s,
        max_correction=model.max_correction_m,
        still_speed=model.correct_below_intent_speed_m_s,
        seed=seed,
        grasp=grasp,
        pinch=pinch,
        **hand,
    )


def make_oat_interface(
    env: Any,
    source: str = "synthetic",
    intrinsics: CameraIntrinsics | None = None,
    placement: str = "below",
    scale: float = 2.5,
    errors: Any = None,
    calibrate: bool = False,
    record_stream: Path | None = None,
    operator_model: Any = None,
    hand: str = "right",
    mirrored: bool = False,
    detector_thread: bool = True,
    hand_model: str = "full",
    wrist: dict | None = None,
    operated_by_person: bool | None = None,
):
    """The OAT interface on `source`, a spec of `oat_teleop.sources.open_source`; "synthetic"
    is the synthetic operator of the env's task, driven by the simulated person
    `operator_model` (`collect.operators.OperatorModel`, default one). `hand`, `mirrored`
    configure the detector (the synthetic operator uses `hand`, "any" = right);
    `detector_thread` runs the camera/file and MediaPipe in their own thread (`PrefetchSource`);
    `hand_model` is MediaPipe's "full" or "lite" landmark model; `wrist` are WristEstimator
    options (`refit`, `hand_scale`); `operated_by_person` overrides what the source's kind
    declares (True: a person engages the clutch with its key even on a video or replay, as
    `collect bench --operator human` does in its tests)."""
    wrist = wrist or {}
    from collect.closed_loop import OperatorIntent
    from collect.oat_interface import OATInterface
    from oat_teleop.sources import open_source, source_kind

    if source == "synthetic":
        source = f"synthetic:{env.unwrapped.task.name}"
    kind = source_kind(source)
    extra: dict[str, Any] = {"record_stream": record_stream, "spec": source}
    if calibrate:
        extra["calibrate_frames"] = CALIBRATION_FRAMES
        extra["pipeline_factory"] = lambda k: make_pipeline(env, k, placement, scale, **wrist)

    closed_loop = None
    if kind.closed_loop:
        # The operator's camera is VIRTUAL_CAMERA; the pipeline gets what a user of an unknown
        # webcam has: `--intrinsics` if given, else the paper's uncalibrated guess (which
        # `--calibrate` then refines), never the virtual camera's exact focal by default.
        guess = CameraIntrinsics.default_guess(VIRTUAL_CAMERA.width, VIRTUAL_CAMERA.height)
        cam = intrinsics or guess
        if errors is None:
            # The demonstrating operator sees through the mild detector model: under the
            # realistic one (MediaPipe's measured 3D errors) it rarely completes a task
            # (benchmarks/README.md), and `collect` is for recording demonstrations.
            from oat_teleop.sources.synthetic import ErrorModel

            errors = ErrorModel.mild()
        operator = make_synthetic_operator(
            VIRTUAL_CAMERA,
            placement,
            scale,
            errors=errors,
            operator_model=operator_model,
            handedness="left" if hand == "left" else "right",
            grasp=HUMAN_GRASP[env.unwrapped.robot.end_effector],
            pinch=human_pinch(env.unwrapped.robot.name),
        )
        closed_loop = OperatorIntent(operator, operator_model)
        src = open_source(source, operator=operator)
    else:
        opts = {} if kind.own_intrinsics else {"hand": hand, "mirrored": mirrored}
        src = open_source(source, intrinsics=intrinsics, model=hand_model, **opts)
        cam = source_intrinsics(src, source, intrinsics)
        if detector_thread and not kind.own_intrinsics:
            from oat_teleop.sources import PrefetchSource

            src = PrefetchSource(src, latest_only=kind.operated_by_person)
        if intrinsics is None and not kind.own_intrinsics:  # a replay records its own
            log.warning(
                "no --intrinsics: using the default guess fx=fy=%.0f px, principal point at the "
                "image centre (pass --intrinsics FILE or --calibrate for metric depth)",
                cam.fx,
            )
    pipeline = make_pipeline(env, cam, placement, scale, **wrist)
    return OATInterface(
        src,
        pipeline,
        cam,
        operated_by_person=(
            kind.operated_by_person if operated_by_person is None else operated_by_person
        ),
        closed_loop=closed_loop,
        **extra,
    )


def source_intrinsics(src: Any, source: str, intrinsics: CameraIntrinsics | None):
    """The intrinsics an opened camera source is used with: `intrinsics` (--intrinsics) when
    they are for its image size, else its own (the default guess for its size). ValueError,
    after closing `src`, when they are for another size or the size is unknown."""
    size = src.image_size
    if (
        intrinsics is not None
        and size is not None
        and size != (intrinsics.width, intrinsics.height)
    ):
        src.close()
        raise ValueError(
            f"--intrinsics are for {intrinsics.width}x{intrinsics.height} px images but "
            f"--source {source} gives {size[0]}x{size[1]}; calibrate at this resolution or "
            "drop --intrinsics (default guess)"
        )
    cam = intrinsics or src.intrinsics
    if cam is None:
        src.close()
        raise ValueError(f"--source {source}: image size unknown; pass --intrinsics FILE")
    return cam


def _wrist_options(args: Any) -> dict:
    from oat_teleop.refit import MODEL_HAND_LENGTH_M

    length = getattr(args, "hand_length", None)
    if length is not None and not 0.10 <= length <= 0.30:
        raise ValueError(f"--hand-length is in metres, 0.10-0.30 (adults ~0.19); got {length}")
    scale = 1.0 if length is None else length / MODEL_HAND_LENGTH_M
    return {"refit": bool(getattr(args, "wrist_refit", False)), "hand_scale": scale}


def build_interface(args: Any, env: Any, view: Any) -> tuple[Any, bool]:
    """(interface, realtime) for the CLI options; real time by default when a person operates
    (the interface declares it)."""
    from collect.interfaces import DeltaController

    layout = env.unwrapped.layout
    if args.interface == "expert":
        from collect.interfaces import ExpertInterface

        iface = ExpertInterface()
        return iface, bool(args.realtime)
    if args.interface in ("keyboard", "spacemouse"):
        if args.source == "synthetic":  # the operator model of `collect bench` on the device
            from collect.operators import OperatorModel, SimKeyboard, SimSpaceMouse

            sim = SimKeyboard if args.interface == "keyboard" else SimSpaceMouse
            device = sim(OperatorModel())
        else:
            from collect.devices import KeyboardDevice, SpaceMouseDevice

            device = KeyboardDevice(view) if args.interface == "keyboard" else SpaceMouseDevice()
        iface = DeltaController(args.interface, device, layout)
        return iface, iface.operated_by_person if args.realtime is None else args.realtime
    intrinsics = load_intrinsics(args.intrinsics) if args.intrinsics else None

    def make(source: str):
        return make_oat_interface(
            env,
            source,
            intrinsics,
            placement=args.camera_placement,
            scale=args.scale,
            calibrate=args.calibrate,
            record_stream=args.record_stream,
            hand=getattr(args, "hand", "right"),
            mirrored=getattr(args, "mirrored", False),
            detector_thread=getattr(args, "detector_thread", True),
            hand_model=getattr(args, "hand_model", "full"),
            wrist=_wrist_options(args),
        )

    source = args.source
    if source == "auto":
        # The webcam if it opens (open_source raises RuntimeError when it does not), else the
        # synthetic operator; say which was chosen and why.
        try:
            iface, source = make("webcam:0"), "webcam:0"
            print("collect: --source auto -> webcam:0", file=sys.stderr)
        except RuntimeError as e:
            iface, source = make("synthetic"), "synthetic"
            print(
                "collect: --source auto -> synthetic (no webcam opened; the synthetic operator "
                f"demonstrates): {e}",
                file=sys.stderr,
            )
    else:
        iface = make(source)
    realtime = iface.operated_by_person if args.realtime is None else args.realtime
    return iface, realtime

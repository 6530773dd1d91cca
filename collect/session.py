"""Wiring: a source spec + an interface name + an env -> a ready interface.

This is the one place where the env (its robot, its scripted expert) meets the hand sources
and the OAT pipeline, so the synthetic operator is built here (DESIGN: the synthetic operator).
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


def make_pipeline(env: Any, intrinsics: CameraIntrinsics, placement: str, scale: float):
    from oat_teleop.pipeline import build_pipeline

    robot = env.unwrapped.robot
    return build_pipeline(
        intrinsics,
        robot.hand_model(),
        robot.name,
        ctrl_from_q=robot.hand_ctrl_from_q,
        placement=placement,
        position_scale=scale,
    )


def make_synthetic_operator(
    intrinsics: CameraIntrinsics, placement: str, scale: float, seed: int = 0, errors=None
):
    from oat_teleop.mapping import base_R_camera_for
    from oat_teleop.sources.synthetic import SyntheticOperator

    return SyntheticOperator(
        intrinsics,
        camera_R_base=base_R_camera_for(placement).T,
        position_scale=scale,
        errors=errors,
        seed=seed,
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
):
    """The OAT interface on `source` ("synthetic", or a spec for `open_source`)."""
    from collect.oat_interface import OATInterface
    from oat_teleop.sources import open_source

    extra: dict[str, Any] = {"record_stream": record_stream}
    if calibrate:
        extra["calibrate_frames"] = CALIBRATION_FRAMES
        extra["pipeline_factory"] = lambda k: make_pipeline(env, k, placement, scale)

    if source.startswith("synthetic"):
        # A calibrated virtual camera, unless self-calibration is asked for: then the pipeline
        # starts from the paper's uncalibrated guess, as it would with an unknown webcam.
        guess = CameraIntrinsics.default_guess(VIRTUAL_CAMERA.width, VIRTUAL_CAMERA.height)
        cam = intrinsics or (guess if calibrate else VIRTUAL_CAMERA)
        operator = make_synthetic_operator(VIRTUAL_CAMERA, placement, scale, errors=errors)
        pipeline = make_pipeline(env, cam, placement, scale)
        return OATInterface(operator, pipeline, cam, auto_engage=True, **extra)
    src = open_source(source, intrinsics=intrinsics)
    size = src.image_size
    want = None if intrinsics is None else (intrinsics.width, intrinsics.height)
    if want is not None and size is not None and size != want:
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
    if intrinsics is None and not source.startswith("replay"):  # a replay records its own
        log.warning(
            "no --intrinsics: using the default guess fx=fy=%.0f px, principal point at the "
            "image centre (pass --intrinsics FILE or --calibrate for metric depth)",
            cam.fx,
        )
    pipeline = make_pipeline(env, cam, placement, scale)
    person = source.startswith("webcam")
    return OATInterface(src, pipeline, cam, auto_engage=not person, **extra)


def build_interface(args: Any, env: Any, view: Any) -> tuple[Any, bool]:
    """(interface, realtime) for the CLI options."""
    from collect.interfaces import DeltaController

    layout = env.unwrapped.robot.action_layout
    if args.interface == "keyboard":
        from collect.devices import KeyboardDevice

        iface = DeltaController("keyboard", KeyboardDevice(view), layout)
        return iface, True if args.realtime is None else args.realtime
    if args.interface == "spacemouse":
        from collect.devices import SpaceMouseDevice

        iface = DeltaController("spacemouse", SpaceMouseDevice(), layout)
        return iface, True if args.realtime is None else args.realtime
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
    person = source.startswith("webcam")
    realtime = person if args.realtime is None else args.realtime
    return iface, realtime

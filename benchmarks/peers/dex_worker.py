"""dex-retargeting 0.5.0 side of benchmarks/bench_dex_retargeting.py; runs in its own venv
(benchmarks/peers/setup_dex_retargeting.sh), never imports this project.

Protocol (binary, stdin/stdout): the driver writes one (21, 3) float64 array of MediaPipe world
landmarks (wrist-relative, camera axes) per frame; the worker answers (3,) float64: the seconds
of `SeqRetargeting.retarget` alone, the mean fingertip-vector error [m] and the thumb-index
distance error [m] of its optimiser's output before its low-pass filter (`get_qpos()`; robot FK
by pinocchio on its own URDF). An all-NaN frame
ends the run.

Input convention: dex-retargeting's own (its example SingleHandDetector): the landmarks turned
into its wrist frame (SVD plane of the wrist, index and middle MCP) and then into the MANO
convention of its configs (OPERATOR2MANO for a right hand).
"""

import sys

import numpy as np
import pinocchio as pin
from dex_retargeting.retargeting_config import RetargetingConfig

OPERATOR2MANO_RIGHT = np.array([[0, 0, -1], [-1, 0, 0], [0, 1, 0]], dtype=float)


def wrist_frame(kp: np.ndarray) -> np.ndarray:
    """dex-retargeting's hand frame from the wrist, index MCP and middle MCP (3, 3)."""
    pts = kp[[0, 5, 9]]
    x_vec = pts[0] - pts[2]
    pts = pts - pts.mean(axis=0, keepdims=True)
    normal = np.linalg.svd(pts)[2][2]
    x = x_vec - (x_vec @ normal) * normal
    x /= np.linalg.norm(x)
    z = np.cross(x, normal)
    if z @ (pts[1] - pts[2]) < 0:
        normal, z = -normal, -z
    return np.stack([x, normal, z], axis=1)


def main() -> None:
    config_path, urdf_dir = sys.argv[1], sys.argv[2]
    RetargetingConfig.set_default_urdf_dir(urdf_dir)
    cfg = RetargetingConfig.load_from_file(config_path)
    rt = cfg.build()
    opt = rt.optimizer
    origin, task = (np.asarray(i) for i in cfg.target_link_human_indices)
    model = opt.robot.model
    data = model.createData()
    frames = {
        n: model.getFrameId(n) for n in cfg.target_origin_link_names + cfg.target_task_link_names
    }
    thumb, index = cfg.target_task_link_names[0], cfg.target_task_link_names[1]
    out, inp = sys.stdout.buffer, sys.stdin.buffer
    while True:
        buf = inp.read(21 * 3 * 8)
        if len(buf) < 21 * 3 * 8:
            return
        kp = np.frombuffer(buf, dtype=np.float64).reshape(21, 3)
        if np.isnan(kp).all():
            return
        kp = kp - kp[0]
        joint_pos = kp @ wrist_frame(kp) @ OPERATOR2MANO_RIGHT
        ref = joint_pos[task] - joint_pos[origin]
        t0 = __import__("time").perf_counter()
        rt.retarget(ref)
        dt = __import__("time").perf_counter() - t0
        q = rt.get_qpos()
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pos = {n: data.oMf[i].translation.copy() for n, i in frames.items()}
        vec = np.array(
            [
                pos[b] - pos[a]
                for a, b in zip(
                    cfg.target_origin_link_names, cfg.target_task_link_names, strict=True
                )
            ]
        )
        err_vec = float(np.linalg.norm(vec - cfg.scaling_factor * ref, axis=1).mean())
        d_robot = np.linalg.norm(pos[thumb] - pos[index])
        err_pinch = abs(d_robot - np.linalg.norm(kp[4] - kp[8]))
        out.write(np.array([dt, err_vec, err_pinch], dtype=np.float64).tobytes())
        out.flush()


if __name__ == "__main__":
    main()

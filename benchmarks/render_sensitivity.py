"""How much the simulated camera's network input changes per wrench component, alone and as a real contact loads them.

VFTS-Net can only read what changes the image. For each wrench component this prints the mean
absolute change of the network's input (the preprocessed crop, values 0-1) per unit of that
component, from a reference wrench; and the same for the loads a contact at the grasp centre
puts on the sensor, where a force and a moment always come together: a force F at the point r
(sensor frame) gives the torque r x F, so a tip force along x comes with Ty = L Fx and one
along y with Tx = -L Fy, L the distance from the sensor to the grasp centre along the
fingers (from the Stretch URDF). When the combined change is much smaller than its parts, the
renderer's cues for that force and that moment cancel where contacts put them, and a network
has little to read the contact by.

Each row: the change per unit (N or N·m), and for the contact rows the ratio of the combined
change to the larger of the two parts alone. No timing: it is deterministic and the same on
every host (nuisance off, so only the wrench changes the image).

Run: python benchmarks/render_sensitivity.py [--gripper tendon] [--holding cloth] [--crop 128]
     [--force 4] [--reference -4 0 -4 0 -0.3 0]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot_io.util.cli import OneLineParser, positive_int, run_script  # noqa: E402

from estimator.model.preprocess import PreprocessConfig, preprocess_array  # noqa: E402
from robot_io.kinematics import StretchKinematics  # noqa: E402
from robot_io.sim.camera import CAMERA_GRIPPERS, HOLDING_KINDS, SimCameraConfig, render_gripper_image  # noqa: E402
from robot_io.wrench import WRENCH_AXES as AXES  # noqa: E402

#: Per-component step sizes (N, N·m): about the skills' contact loads.
STEPS = np.array([4.0, 4.0, 4.0, 1.0, 1.0, 0.2])


def grasp_centre_lever(kinematics: StretchKinematics | None = None) -> np.ndarray:
    """The grasp centre's position in the sensor frame (m), from the Stretch URDF, at the
    joints' zero positions (the gripper's own geometry does not depend on them)."""
    kin = kinematics or StretchKinematics()
    joints = {j: 0.0 for j in ("base_x", "base_theta", "lift", "arm", "wrist_yaw", "wrist_pitch", "wrist_roll")}
    return np.asarray(kin.fk(joints, "grasp_center", relative_to="sensor").translation, float)


def crop_change(reference: np.ndarray, delta: np.ndarray, config: SimCameraConfig, holding: str | None,
                preprocess: PreprocessConfig) -> float:
    """Mean absolute change of the preprocessed crop (0-1) when the wrench goes from
    ``reference`` to ``reference + delta`` (N, N·m, sensor frame)."""
    def crop(w: np.ndarray) -> np.ndarray:
        return preprocess_array(render_gripper_image(w, 0.0, holding=holding, config=config), preprocess)[0]

    return float(np.abs(crop(reference + delta) - crop(reference)).mean())


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="render_sensitivity", description=__doc__.splitlines()[0])
    ap.add_argument("--gripper", choices=CAMERA_GRIPPERS, default="tendon", help="the gripper the frames show")
    ap.add_argument("--holding", choices=(*HOLDING_KINDS, "none"), default="cloth",
                    help="what the gripper holds in the frames")
    ap.add_argument("--crop", type=positive_int, default=128,
                    help="network input (px): 128 (vfts_synthetic.yaml) or 224")
    ap.add_argument("--force", type=float, default=4.0, help="contact force of the contact rows (N)")
    ap.add_argument("--reference", type=float, nargs=6, default=[-4.0, 0.0, -4.0, 0.0, -0.3, 0.0],
                    help="reference wrench (N, N·m): the default is about the cloth pressed on a limb")
    args = ap.parse_args(argv)
    config = SimCameraConfig(gripper=args.gripper, nuisance=False, motion_blur=False)
    pre = PreprocessConfig() if args.crop == 224 else PreprocessConfig(
        resize_short=round(args.crop * 275 / 224), crop_size=args.crop, crop_top=round(args.crop * 51 / 224))
    holding = None if args.holding == "none" else args.holding
    ref = np.asarray(args.reference, float)
    r = grasp_centre_lever()
    print(f"{args.gripper} gripper, holding {args.holding}, {args.crop} px crop; reference wrench "
          f"{np.round(ref, 2).tolist()}; grasp centre in the sensor frame {np.round(r, 3).tolist()} m")
    print(f"\n{'component':<34} | step | crop change per unit (1e-3 per N or N·m)")
    for i, axis in enumerate(AXES):
        d = np.zeros(6)
        d[i] = STEPS[i]
        print(f"{axis + ' alone':<34} | {STEPS[i]:4g} | {1e3 * crop_change(ref, d, config, holding, pre) / STEPS[i]:8.2f}")
    print(f"\n{'contact at the grasp centre':<34} | part alone (1e-3) | together (1e-3) | together / larger part")
    worst = float("inf")
    for k, axis in ((0, "Fx"), (1, "Fy")):
        f = np.zeros(3)
        f[k] = args.force
        wrench = np.concatenate([f, np.cross(r, f)])
        moment = int(np.argmax(np.abs(wrench[3:]))) + 3
        parts = []
        for idx in (k, moment):
            d = np.zeros(6)
            d[idx] = wrench[idx]
            parts.append(crop_change(ref, d, config, holding, pre))
        both = crop_change(ref, wrench, config, holding, pre)
        ratio = both / max(parts)
        worst = min(worst, ratio)
        label = f"{axis} {args.force:g} N with {AXES[moment]} {wrench[moment]:+.2f} N·m"
        print(f"{label:<34} | {1e3 * parts[0]:6.2f}, {1e3 * parts[1]:6.2f} | {1e3 * both:15.2f} | {ratio:6.2f}")
    print(f"\nsmallest together / larger part: {worst:.2f} (1 or more: the cues add; well under 1: they cancel)")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script("render_sensitivity", main))

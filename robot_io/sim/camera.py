"""A synthetic eye-in-hand image of the soft gripper, for running camera pipelines in simulation.

:func:`render_gripper_image` draws, with a few OpenCV calls (polygons, ellipses, lines; no 3D
renderer), a *schematic* view of what the Stretch's fisheye camera above the gripper sees: a
procedural, vignetted background of the chosen environment, the gripper housing at the bottom,
and two soft fingers whose tips move and deform with the wrench, as the flexures of the real
gripper bend under load. The gripper sits inside the bottom-centre region that VFTS-Net's crop
keeps (:mod:`estimator.model.preprocess`), centred on the crop column of the chosen gripper. It is a
stand-in for running and training pipelines end to end without a robot, not a photorealistic
rendering: a network trained on these frames will not read meaningful forces from real ones.

Compliance model (sensor frame, the authors' image convention: image right = -Fy, image
down = +Fx; gains at a 640 px wide image, for the ``"tendon"`` gripper; the ``"pneumatic"``
gripper multiplies every gain by ``PNEUMATIC_SOFTNESS``; saturation limits are the same). Every
displacement and angle saturates smoothly: it is linear up to half of its limit and then
approaches the limit as ``tanh`` (:func:`_saturate`), so a huge load never leaves the view:

- **Fx, Fy** (``FORCE_GAIN_PX_PER_N`` = 5 px/N, limit ``MAX_TIP_SHIFT`` = 0.28 of the image
  height): both fingertips translate in the image plane (+Fx down, +Fy left), the middle of
  each finger by half as much (a flexure clamped at the base, loaded at the tip).
- **Fz** (the least visible force, as in the paper, where z-force was hardest): a push along
  the fingers toward the palm (-Fz) buckles each finger outward by ``FZ_BOW_PX_PER_N`` =
  3 px/N at its middle (limit ``MAX_FZ_BOW_PX`` = 60 px), brings the tips closer to the lens
  (the pads grow by ``FZ_SCALE_PER_N`` = 2 %/N, limit ``MAX_FZ_SCALE`` = 50 %) and moves them
  toward the housing by ``FZ_GAIN_PX_PER_N`` = 0.8 px/N (limit ``MAX_FZ_SHIFT`` = 0.05 of the
  height); +Fz (a pull) does the opposite. The tips move a sixth as far per newton as under Fx.
- **Tx** (``TILT_GAIN_DEG_PER_NM`` = 35 deg/(N·m), limit ``MAX_TILT_DEG`` = 60 deg): the pair
  of fingertips rocks out of the image plane about the image-vertical axis: for +Tx the left tip
  moves away from the lens (its pad shrinks by up to ``TILT_DEPTH_SCALE`` = 50 % times
  ``sin(tilt)`` and moves up by ``TILT_DEPTH_PX`` = 30 px times ``sin(tilt)``), the right tip
  toward it (pad grows, moves down); both pads foreshorten across (ellipse width times
  ``cos(tilt)``) and show their side wall (a lighter crescent, offset ``TILT_RIM_SHIFT`` = 1.0
  pad radius times ``sin(tilt)``) on the image-left side, while each pad's dome (its lighter
  apex) moves ``TILT_DOME_SHIFT`` = 1.2 radii times ``sin(tilt)`` (at most 0.55) the other way.
  Wall and dome move to first order in the tilt, so a small tilt is seen where foreshortening
  (second order) is not, and they tell a tilt from a translation (Fx, Fy move a pad whole).
  Both tips also swing right in the image by ``TILT_SWING_PX`` = 60 px times ``sin(tilt)``
  (the middles of the fingers stay: a moment bends the distal end), the way -Fy moves them.
- **Ty** (same gain and limit): the fingertips pitch out of the image plane about the
  image-horizontal axis: for +Ty both tips swing down in the image by ``TILT_SWING_PX`` times
  ``sin(tilt)`` while the middles of the fingers stay (unlike Fx, which moves them too), the
  pads foreshorten along the finger (ellipse height times ``cos(tilt)``) and show their wall
  below the pad (above it for -Ty), the dome moving up.
- **A contact's force and moment add.** A force F at the grasp centre, L = 0.23 m along the
  fingers (Stretch URDF), loads the sensor with F and its moment r x F together: Fx with
  Ty = L Fx, Fy with Tx = -L Fy. Each moment swings the tips the way its force moves them, so
  the pair moves them further than either alone (``benchmarks/render_sensitivity.py`` prints
  the ratio: 1.3-1.7 at the defaults). Were +Ty to swing the tips up, a contact's Fx and Ty
  would half cancel in the image, and a network trained on such frames would miss contacts.
- **Tz** (``TWIST_GAIN_RAD_PER_NM`` = 1.0 rad/(N·m), limit ``MAX_TWIST_RAD`` = 1.0 rad): the
  pair of fingertips turns about its midpoint, positive counter-clockwise as seen in the
  image; the pad ellipses turn with it.

Fx, Ty and Fz all move the tips along the image vertical, Fy and Tx along the horizontal;
each sum saturates at ``MAX_TIP_SHIFT`` as well, so no combination of loads takes a tip out of the view. The gains
are sized so that the wrenches of the data protocol (up to 25 N and a few N·m) stay mostly in
the linear range (Fx reaches its knee at 13 N, Tx and Ty at 0.86 N·m).

The aperture spreads the tips by ``APERTURE_PX_PER_M`` px/m.

Grippers (:data:`CAMERA_GRIPPERS`, chosen by :class:`SimCameraConfig`): ``"tendon"`` (dark thin
fingers with reddish silicone pads, centred on the tendon crop, 0.467 of the width) and
``"pneumatic"`` (softer, ``PNEUMATIC_SOFTNESS`` times the deflection; thick rounded blue
bellows fingers with yellow tips and a grey housing, centred on the pneumatic crop, 0.534 of
the width).

Backgrounds (``SimCameraConfig.environment`` and ``variant``): the procedural rooms of
:mod:`robot_io.sim.backgrounds`. Nuisance (``SimCameraConfig.nuisance``): light, colour cast,
a fold of a held fabric over a finger and sensor noise, varying with the session and slowly
over its frames (:mod:`robot_io.sim.nuisance`).

Optional recorder effects: ``jpeg_quality`` (JPEG encode and decode, as a recorder would) and
motion blur: with ``motion_blur`` on, a camera moving at ``wrist_speed`` m/s blurs the
*background* (the gripper moves with the camera and stays sharp) with a horizontal box kernel
of ``BLUR_PX_PER_M_S`` = 60 px per m/s (at most ``MAX_BLUR_PX`` = 15 px; below 2 px none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number, check_seed
from ..wrench import as_wrench
from .backgrounds import ALL_ENVIRONMENTS, background
from .nuisance import add_sensor_noise, apply_lighting, nuisance_at

__all__ = [
    "render_gripper_image",
    "SimCameraConfig",
    "CAMERA_GRIPPERS",
    "HOLDING_KINDS",
    "FORCE_GAIN_PX_PER_N",
    "FZ_GAIN_PX_PER_N",
    "FZ_SCALE_PER_N",
    "TILT_GAIN_DEG_PER_NM",
    "TWIST_GAIN_RAD_PER_NM",
    "FZ_BOW_PX_PER_N",
    "PNEUMATIC_SOFTNESS",
    "APERTURE_PX_PER_M",
    "BLUR_PX_PER_M_S",
]

#: Things the gripper can be drawn holding (besides None).
HOLDING_KINDS: tuple[str, ...] = ("cloth", "blanket", "rigid")
#: Grippers the camera can show.
CAMERA_GRIPPERS: tuple[str, ...] = ("tendon", "pneumatic")

#: Fingertip displacement per newton of Fx or Fy (px/N at a 640 px wide image).
FORCE_GAIN_PX_PER_N = 5.0
#: Largest fingertip shift from Fx/Fy, as a fraction of the image height.
MAX_TIP_SHIFT = 0.28
#: Fingertip shift toward the housing per newton of -Fz (px/N at 640 px width).
FZ_GAIN_PX_PER_N = 0.8
#: Largest Fz shift, as a fraction of the image height.
MAX_FZ_SHIFT = 0.05
#: Relative growth of the pads per newton of -Fz (1/N).
FZ_SCALE_PER_N = 0.02
#: Largest relative change of the pad size from Fz.
MAX_FZ_SCALE = 0.5
#: Outward bow of the middle of each finger per newton of -Fz (px/N at 640 px width): a soft
#: finger pushed along its length buckles sideways.
FZ_BOW_PX_PER_N = 3.0
#: Largest bow (px at 640 px width).
MAX_FZ_BOW_PX = 60.0
#: Out-of-plane tilt of the fingertips per N·m of Tx or Ty (deg/(N·m)).
TILT_GAIN_DEG_PER_NM = 35.0
#: Largest out-of-plane tilt (deg).
MAX_TILT_DEG = 60.0
#: Pad size change of a tip moved toward / away from the lens by a Tx rock, times sin(tilt).
TILT_DEPTH_SCALE = 0.5
#: Vertical shift (px at 640 px width) of a tip moved toward the lens by a Tx rock, times sin(tilt).
TILT_DEPTH_PX = 30.0
#: Swing (px at 640 px width) of the tips under a moment, times sin(tilt): down for +Ty, right for +Tx.
TILT_SWING_PX = 60.0
#: Side wall of a tilted pad: the rim shows offset by this times the pad radius times sin(tilt).
TILT_RIM_SHIFT = 1.0
#: The pad's dome (a lighter apex, 0.4 of the pad radius) moves from the pad's centre by this
#: times the pad radius times sin(tilt), away from the side that shows its rim (at most 0.55 r).
TILT_DOME_SHIFT = 1.2
#: Twist of the fingertip pair per N·m of Tz (rad/(N·m)).
TWIST_GAIN_RAD_PER_NM = 1.0
#: Largest twist of the fingertip pair (rad).
MAX_TWIST_RAD = 1.0
#: The pneumatic gripper's deflection per unit load, times the tendon gripper's.
PNEUMATIC_SOFTNESS = 1.8
#: Fingertip gap in pixels per metre of aperture (px/m at a 640 px wide image).
APERTURE_PX_PER_M = 1400.0
#: Motion-blur length per m/s of camera speed (px at 640 px width).
BLUR_PX_PER_M_S = 60.0
#: Longest motion blur (px at 640 px width).
MAX_BLUR_PX = 15.0

_MIN_SIZE = 32


@dataclass(frozen=True)
class _GripperLook:
    centre_x: float  # fraction of the width (the gripper's crop column)
    softness: float
    finger_w: float  # px at 640
    pad_r: float  # px at 640
    finger: tuple[int, int, int]
    edge: tuple[int, int, int]
    pad: tuple[int, int, int]
    rim: tuple[int, int, int]
    dome: tuple[int, int, int]
    housing: tuple[int, int, int]
    housing_axes: tuple[float, float]  # fractions of (width, height)
    bellows: bool


_LOOKS = {
    "tendon": _GripperLook(0.467, 1.0, 32.0, 26.0, (38, 36, 40), (70, 70, 76), (60, 62, 150), (30, 30, 100),
                           (120, 130, 230), (30, 30, 32), (0.17, 0.17), False),
    "pneumatic": _GripperLook(0.534, PNEUMATIC_SOFTNESS, 48.0, 32.0, (150, 95, 30), (95, 55, 15), (40, 190, 235),
                              (150, 235, 255), (140, 245, 255), (85, 85, 90), (0.21, 0.13), True),
}
_HOLDING_BGR = {"cloth": (190, 120, 40), "blanket": (120, 170, 200), "rigid": (50, 150, 60)}
_RIGID_TOP_BGR = (110, 210, 120)


@dataclass(frozen=True)
class SimCameraConfig(ConfigBase):
    """How the simulated eye-in-hand camera looks (see the module docstring).

    Attributes:
        gripper: one of :data:`CAMERA_GRIPPERS` (``"tendon"`` or the softer ``"pneumatic"``).
        environment: one of :data:`~robot_io.sim.backgrounds.ALL_ENVIRONMENTS`, the textured
            background (the rooms of :data:`~robot_io.sim.backgrounds.ENVIRONMENTS`, or a
            randomized one).
        nuisance: vary light level and direction, colour cast, occlusion of a finger by a held
            object and sensor noise with the seed and frame index (deterministic).
        jpeg_quality: None, or 1-100: JPEG-encode and decode the frame as a recorder would.
        motion_blur: blur the background when the camera moves (``wrist_speed``).
        variant: which instance of the environment (int >= 0): 0 is its canonical look, any
            other value another room of the same kind, with its own pattern scale, angle and
            colours (see :func:`robot_io.sim.backgrounds.background`); synthetic datasets give
            every session its own.
    """

    gripper: str = "tendon"
    environment: str = "bed_sheets"
    nuisance: bool = True
    jpeg_quality: int | None = None
    motion_blur: bool = True
    variant: int = 0

    def __post_init__(self) -> None:
        check_fields(self)
        if self.gripper not in CAMERA_GRIPPERS:
            raise ValueError(
                f"SimCameraConfig.gripper must be one of {', '.join(CAMERA_GRIPPERS)}, got {self.gripper!r}"
            )
        if self.environment not in ALL_ENVIRONMENTS:
            raise ValueError(
                f"SimCameraConfig.environment must be one of {', '.join(ALL_ENVIRONMENTS)}, got {self.environment!r}"
            )
        if self.variant < 0:
            raise ValueError(f"SimCameraConfig.variant must be an int >= 0, got {self.variant!r}")
        q = self.jpeg_quality
        if q is not None and not 1 <= q <= 100:
            raise ValueError(f"SimCameraConfig.jpeg_quality must be None or an int in [1, 100], got {q!r}")


_DEFAULT_CONFIG = SimCameraConfig()


def _check_size(name: str, value: object) -> int:
    """Return an image dimension (px) as int, or raise ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an int number of pixels, got {value!r}")
    if value < _MIN_SIZE:
        raise ValueError(f"{name} must be >= {_MIN_SIZE} px, got {value}")
    return int(value)


def _check_int(name: str, value: object) -> int:
    """Return ``value`` as int, or raise ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an int, got {value!r}")
    return int(value)


def _saturate(x: float, limit: float) -> float:
    """``x`` unchanged up to half of ``limit``, then smoothly approaching ``limit`` (tanh knee)."""
    knee = 0.5 * limit
    a = abs(x)
    if a <= knee or knee <= 0.0:
        return x if knee > 0.0 else 0.0
    return math.copysign(knee + knee * math.tanh((a - knee) / knee), x)


# ---------------------------------------------------------------------------- geometry
def _finger_centreline(base: np.ndarray, tip: np.ndarray, shift: np.ndarray, swing: np.ndarray,
                       bow: np.ndarray | None = None, n: int = 9) -> np.ndarray:
    """Points (px) of a bent finger from ``base`` to ``tip``.

    A cubic Bezier: the tip translation ``shift`` (a force) moves the middle by half as much (a
    flexure clamped at the base, loaded at the tip); the tip ``swing`` (a moment) moves only the
    distal end, so the finger curls near its tip. ``tip`` already includes both. ``bow`` (an
    axial load, Fz) pushes the middle of the finger sideways and leaves both ends in place.
    """
    s = np.linspace(0.0, 1.0, n)[:, None]
    rest_tip = tip - shift - swing
    c1 = base + (rest_tip - base) / 3.0 + 0.3 * shift
    c2 = base + 2.0 * (rest_tip - base) / 3.0 + 0.75 * shift
    if bow is not None:  # the Bezier's middle moves by 3/4 of the control points' offset
        c1 = c1 + bow / 0.75
        c2 = c2 + bow / 0.75
    return (1 - s) ** 3 * base + 3 * (1 - s) ** 2 * s * c1 + 3 * (1 - s) * s**2 * c2 + s**3 * tip


_SHIFT = 4  # fractional bits of the drawing coordinates: shapes move and grow in 1/16 px steps
_ONE = 1 << _SHIFT


def _pt(p: np.ndarray) -> tuple[int, int]:
    """A point (px) as OpenCV fixed-point coordinates (``_SHIFT`` fractional bits)."""
    return int(round(float(p[0]) * _ONE)), int(round(float(p[1]) * _ONE))


def _ax(a: float, b: float) -> tuple[int, int]:
    """Ellipse half-axes (px, >= 1) as fixed-point."""
    return int(round(max(1.0, a) * _ONE)), int(round(max(1.0, b) * _ONE))


def render_gripper_image(
    wrench_sensor: np.ndarray,
    aperture_m: float,
    *,
    width: int = 640,
    height: int = 480,
    holding: str | None = None,
    seed: int = 0,
    frame_index: int = 0,
    config: SimCameraConfig | None = None,
    wrist_speed: float = 0.0,
) -> np.ndarray:
    """Draw a schematic eye-in-hand image of the soft gripper under a given wrench.

    A stand-in so that camera pipelines run end to end in simulation, not a photorealistic
    rendering (see the module docstring for how each wrench component shows). The same
    arguments always give the same image.

    Args:
        wrench_sensor: ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m) in the sensor frame, the force the
            world applies to the gripper. Fx moves the fingertips down the image, Fy to the left
            (image right = -Fy), Fz changes their apparent size, Tx and Ty tilt them out of the
            image plane, Tz twists them.
        aperture_m: fingertip gap (m), >= 0; drawn at ``APERTURE_PX_PER_M`` px/m (640 px width).
        width: image width (px), >= 32.
        height: image height (px), >= 32.
        holding: None, ``"cloth"``, ``"blanket"`` or ``"rigid"`` (a block between the fingertips).
        seed: seed of the session's nuisance and noise (int >= 0).
        frame_index: frame number (int); it moves the noise and the slow nuisance drift.
        config: the camera's look (:class:`SimCameraConfig`); None: the defaults.
        wrist_speed: speed of the camera (m/s, >= 0); with ``config.motion_blur`` it blurs the
            background by ``BLUR_PX_PER_M_S`` px per m/s.

    Returns:
        A fresh BGR uint8 image of shape (height, width, 3).

    Raises:
        InvalidWrenchError: ``wrench_sensor`` is not 6 finite numbers (a ValueError).
        ValueError: any other argument is out of range or of the wrong type.
    """
    w = as_wrench(wrench_sensor, "wrench_sensor")
    if isinstance(aperture_m, bool) or not isinstance(aperture_m, (int, float, np.integer, np.floating)):
        raise ValueError(f"aperture_m must be a number in m, got {aperture_m!r}")
    aperture = float(aperture_m)
    if not math.isfinite(aperture) or aperture < 0.0:
        raise ValueError(f"aperture_m must be a finite gap >= 0 m, got {aperture}")
    width = _check_size("width", width)
    height = _check_size("height", height)
    if holding is not None and holding not in HOLDING_KINDS:
        raise ValueError(f"holding must be None or one of {', '.join(HOLDING_KINDS)}, got {holding!r}")
    seed = check_seed("seed", seed)
    frame_index = _check_int("frame_index", frame_index)
    if config is None:
        config = _DEFAULT_CONFIG
    elif not isinstance(config, SimCameraConfig):
        raise ValueError(f"config must be a SimCameraConfig or None, got {type(config).__name__}")
    speed = check_number("wrist_speed", wrist_speed, nonneg=True)
    look = _LOOKS[config.gripper]
    nuis = nuisance_at(seed, frame_index) if config.nuisance else None

    sx = width / 640.0
    sy = height / 480.0
    scale = min(sx, sy)

    # Background: the environment's texture, motion-blurred when the camera moves.
    bg = background(config.environment, width, height, config.variant)
    blur_px = int(round(min(BLUR_PX_PER_M_S * speed, MAX_BLUR_PX) * sx)) if config.motion_blur else 0
    img = cv2.blur(bg, (blur_px, 1), borderType=cv2.BORDER_REFLECT) if blur_px >= 2 else bg.copy()

    cx = look.centre_x * width
    fx, fy, fz, tx, ty, tz = (float(v) for v in w)
    k = look.softness

    # Fingertip displacement (px): image right = -Fy, image down = +Fx; saturated to stay in view.
    max_shift = MAX_TIP_SHIFT * height
    gain = FORCE_GAIN_PX_PER_N * scale * k
    shift = np.array([_saturate(-gain * fy, max_shift), _saturate(gain * fx, max_shift)])
    fz_shift = _saturate(-FZ_GAIN_PX_PER_N * scale * k * fz, MAX_FZ_SHIFT * height)  # + = toward the housing
    fz_scale = 1.0 + _saturate(-FZ_SCALE_PER_N * k * fz, MAX_FZ_SCALE)
    fz_bow = _saturate(-FZ_BOW_PX_PER_N * scale * k * fz, MAX_FZ_BOW_PX * scale)  # + = outward
    tilt_x = math.radians(_saturate(TILT_GAIN_DEG_PER_NM * k * tx, MAX_TILT_DEG))
    tilt_y = math.radians(_saturate(TILT_GAIN_DEG_PER_NM * k * ty, MAX_TILT_DEG))
    twist = _saturate(TWIST_GAIN_RAD_PER_NM * k * tz, MAX_TWIST_RAD)
    sin_x, sin_y = math.sin(tilt_x), math.sin(tilt_y)
    # A moment bends a finger the way the tip force that makes it at the grasp centre does (a
    # tip force Fx comes with Ty = L Fx, Fy with Tx = -L Fy): +Ty swings the tips down like +Fx,
    # -Tx swings them left like +Fy, so a contact's force and moment add in the image.
    swing = np.array([TILT_SWING_PX * scale * sin_x, TILT_SWING_PX * scale * sin_y])
    # Fx, Ty and Fz all move the tips along the image vertical, Fy and Tx along the horizontal:
    # each sum saturates too, so that no combination leaves the view.
    horizontal = shift[0] + swing[0]
    if horizontal != 0.0:
        squeeze = _saturate(horizontal, max_shift) / horizontal
        shift[0] *= squeeze
        swing[0] *= squeeze
    vertical = shift[1] + swing[1] + fz_shift
    if vertical != 0.0:
        squeeze = _saturate(vertical, max_shift) / vertical
        shift[1] *= squeeze
        swing[1] *= squeeze
        fz_shift *= squeeze

    half_gap = 0.5 * min(APERTURE_PX_PER_M * aperture * sx, 0.8 * width)
    tip_y = 0.56 * height
    base_y = 0.90 * height
    base_half = 0.07 * width
    mid = np.array([cx, tip_y + fz_shift]) + shift + swing
    c, s = math.cos(twist), math.sin(twist)
    # Image y points down, so a counter-clockwise turn on screen is (x, y) -> (x c + y s, -x s + y c).
    tips = []
    depth = (-sin_x, sin_x)  # +Tx: the left tip goes away from the lens (-), the right one toward it (+)
    for o, d in zip((-half_gap, half_gap), depth):
        tips.append(mid + np.array([o * c, -o * s]) + np.array([0.0, TILT_DEPTH_PX * scale * d]))
    bases = [np.array([cx - base_half, base_y]), np.array([cx + base_half, base_y])]

    # Gripper housing: a rounded body entering from the bottom edge.
    ax, ay = look.housing_axes
    cv2.ellipse(img, _pt((cx, 1.02 * height)), _ax(ax * width, ay * height), 0.0, 180.0, 360.0,
                look.housing, -1, cv2.LINE_AA, _SHIFT)
    if look.bellows:  # the pneumatic supply tube
        cv2.line(img, _pt((cx + 0.12 * width, height)), _pt((cx + 0.05 * width, 0.93 * height)), (60, 60, 60),
                 max(2, int(round(9 * scale))), cv2.LINE_AA, _SHIFT)

    finger_w = max(3, int(round(look.finger_w * scale)))
    pad_base = look.pad_r * scale * fz_scale

    if holding is not None:
        centre = 0.5 * (tips[0] + tips[1])
        angle = -math.degrees(twist)
        if holding == "rigid":
            # A block held between the pads: its front face and a lighter top face.
            bw = max(4.0, 2.0 * half_gap - 1.2 * pad_base)
            bh = max(4.0, 60.0 * scale)
            top = max(2.0, 16.0 * scale)
            pts = np.array([[-bw / 2, -bh / 2], [bw / 2, -bh / 2], [bw / 2, bh / 2], [-bw / 2, bh / 2]])
            rot = np.array([[c, s], [-s, c]])
            face = ((pts @ rot.T + centre) * _ONE).round().astype(np.int32)
            lid = ((np.array([[-bw / 2, -bh / 2], [bw / 2, -bh / 2], [bw / 2 - top, -bh / 2 - top],
                              [-bw / 2 + top, -bh / 2 - top]]) @ rot.T + centre) * _ONE).round().astype(np.int32)
            cv2.fillConvexPoly(img, face, _HOLDING_BGR["rigid"], cv2.LINE_AA, _SHIFT)
            cv2.fillConvexPoly(img, lid, _RIGID_TOP_BGR, cv2.LINE_AA, _SHIFT)
        else:
            centre = centre + np.array([0.0, -0.02 * height])
            if holding == "cloth":
                axes = _ax(max(4.0, half_gap + 20 * scale), max(3.0, 28 * scale))
            else:
                axes = _ax(max(6.0, half_gap + 70 * scale), max(4.0, 60 * scale))
            cv2.ellipse(img, _pt(centre), axes, angle, 0.0, 360.0, _HOLDING_BGR[holding], -1, cv2.LINE_AA, _SHIFT)

    edge_w = finger_w + max(2, int(round(4 * scale)))
    for i, (base, tip) in enumerate(zip(bases, tips)):
        centreline = _finger_centreline(base, tip, shift, swing, np.array([fz_bow * (1.0 if i else -1.0), 0.0]))
        line = np.round(centreline * _ONE).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [line], False, look.edge, edge_w, cv2.LINE_AA, _SHIFT)
        cv2.polylines(img, [line], False, look.finger, finger_w, cv2.LINE_AA, _SHIFT)
        if look.bellows:  # ridges across the bellows
            for j in (2, 4, 6):
                p, q = centreline[j], centreline[j + 1]
                t = q - p
                t = t / max(1e-6, math.hypot(*t))
                nrm = np.array([-t[1], t[0]]) * 0.5 * edge_w
                cv2.line(img, _pt(p + nrm), _pt(p - nrm), look.edge, max(1, int(round(3 * scale))), cv2.LINE_AA,
                         _SHIFT)
        # The pad: an ellipse foreshortened by the out-of-plane tilt, its size set by its depth
        # (Fz, Tx rock), turned with the twist; the side rim shows on the tilted side.
        r = pad_base * (1.0 + TILT_DEPTH_SCALE * depth[i])
        axes = _ax(r * math.cos(tilt_x), r * math.cos(tilt_y))
        side = np.array([-sin_x, sin_y])
        side = np.array([side[0] * c + side[1] * s, -side[0] * s + side[1] * c])  # turned with the twist
        rim = side * TILT_RIM_SHIFT * r
        ang = -math.degrees(twist)
        if abs(rim[0]) + abs(rim[1]) >= 0.5:
            cv2.ellipse(img, _pt(tip + rim), _ax(r, r), ang, 0.0, 360.0, look.rim, -1, cv2.LINE_AA, _SHIFT)
        cv2.ellipse(img, _pt(tip), axes, ang, 0.0, 360.0, look.pad, -1, cv2.LINE_AA, _SHIFT)
        dome = -side * TILT_DOME_SHIFT * r
        dome_len = math.hypot(*dome)
        if dome_len > 0.55 * r:
            dome *= 0.55 * r / dome_len
        cv2.ellipse(img, _pt(tip + dome), _ax(0.4 * r * math.cos(tilt_x), 0.4 * r * math.cos(tilt_y)), ang, 0.0,
                    360.0, look.dome, -1, cv2.LINE_AA, _SHIFT)

    if holding == "cloth":
        # The cloth is pinched between the pads: draw its middle over the fingers.
        centre = 0.5 * (tips[0] + tips[1])
        cv2.ellipse(img, _pt(centre), _ax(max(3.0, half_gap - pad_base, 4.0), max(2.0, 10 * scale)),
                    -math.degrees(twist), 0.0, 360.0, _HOLDING_BGR["cloth"], -1, cv2.LINE_AA, _SHIFT)
    if nuis is not None and holding in ("cloth", "blanket"):
        # A fold of the held fabric over the middle of one finger (never its pad).
        i = nuis.side
        b, t = bases[i], tips[i]
        a = 0.35 + 0.3 * nuis.occlusion  # centre of the fold along the finger
        p = b + a * (t - b)
        length = nuis.occlusion * math.hypot(*(t - b))
        ang = math.degrees(math.atan2(t[1] - b[1], t[0] - b[0]))
        outward = np.array([-1.0 if i == 0 else 1.0, 0.0]) * 0.45 * edge_w  # from the outer side of the finger
        cv2.ellipse(img, _pt(p + outward), _ax(max(2.0, 0.5 * length), max(2.0, 0.6 * edge_w)), ang, 0.0, 360.0,
                    _HOLDING_BGR[holding], -1, cv2.LINE_AA, _SHIFT)

    if nuis is not None:
        img = add_sensor_noise(apply_lighting(img, nuis), seed, frame_index)
    if config.jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(config.jpeg_quality)])
        if not ok:  # pragma: no cover - OpenCV always encodes a uint8 BGR image
            raise RuntimeError("JPEG encoding of the simulated frame failed")
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return img

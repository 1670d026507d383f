"""How an imported creature stands and steps: rest legs, ride height and walking parameters from its rig.

A bind pose is not always a standing pose. Where the legs reach down to the
ground the rest legs keep the bind pose and only the body drops until no
upright leg is stretched past ``upright_stretch`` of its reach (a sprawled
leg past ``sprawl_stretch``), so the knees are bent enough to swing. Where they are spread flat or
raised (as spiders are usually modelled), every leg is re-posed: its tip is
put on the ground ``stance_reach`` of its length out from the hip, with the
body ``stance_ride`` of the legs' length up, the knees arching up.

The walking parameters then follow from the legs (:func:`walking_params`):
step size and height from the shortest leg's reach, ride height from the
stance, speed and step time in proportion to the hip height (so creatures of
one shape walk alike at every size).
"""

from __future__ import annotations

import numpy as np

from ecs_loco.components.limb import mid_index
from ecs_loco.core.fabrik import solve_fabrik
from ecs_loco.gltf.tuning import SETUP_TUNING, SetupTuning

__all__ = ["SETUP_TUNING", "SetupTuning", "settle", "walking_params"]


def two_bone_reach(rest: np.ndarray) -> float:
    """Hip to mid joint plus mid joint to tip of a rest chain ``(J, 3)``: the reach a two-bone solve sees."""
    m = mid_index(rest)
    return float(np.linalg.norm(rest[m] - rest[0]) + np.linalg.norm(rest[-1] - rest[m]))


def settle(rests: list[np.ndarray], ground: float, tuning: SetupTuning = SETUP_TUNING
           ) -> tuple[list[np.ndarray], float, float, str, bool]:
    """``(rest legs, ride height, hip height, why, re-posed)`` from bind-pose legs ``rests`` ``(J_i, 3)`` body frame.

    ``ground``: the bind pose's ground height in body frame (its lowest foot).
    """
    lengths = np.array([float(np.linalg.norm(np.diff(r, axis=0), axis=1).sum()) for r in rests])
    drops = np.array([float(r[0, 1] - r[-1, 1]) for r in rests])
    if float(np.median(drops / lengths)) < tuning.spread_drop:
        ride = tuning.stance_ride * float(np.median(lengths))
        legs = [_stand(r, length, ride, tuning.stance_reach) for r, length in zip(rests, lengths)]
        why = (f"bind pose legs spread or raised (tips {float(np.median(drops)):+.3f} m below the hips): re-posed "
               f"standing at {tuning.stance_ride:g} of the median leg length {float(np.median(lengths)):.3g} m")
        return legs, ride, ride, why, True
    ride = -ground
    reach = np.array([two_bone_reach(r) for r in rests])
    hip_height = np.array([r[0, 1] - ground for r in rests])
    horizontal = np.array([np.hypot(*(r[0] - r[-1])[[0, 2]]) for r in rests])
    # An upright leg (a mammal's) needs a bent knee to swing under its hip; a sprawled one already has it.
    upright = horizontal < tuning.upright_share * reach
    stretch = np.where(upright, tuning.upright_stretch, tuning.sprawl_stretch)
    allowed = np.sqrt(np.maximum((stretch * reach) ** 2 - horizontal**2, 0.0))
    lower = float(np.clip(np.max(hip_height - allowed), 0.0, (1.0 - tuning.min_ride_share) * ride))
    ride -= lower
    why = f"hips {-ground:.3g} m above the bind pose's feet"
    if lower > 0:
        kind = "upright" if upright.all() else "sprawled" if not upright.any() else "upright and sprawled"
        why += (f", lowered {lower:.3g} m so no leg ({kind}) is stretched past "
                f"{tuning.upright_stretch:g} (upright) / {tuning.sprawl_stretch:g} (sprawled) of its reach")
    return rests, ride, -ground, why, False


def _stand(rest: np.ndarray, length: float, ride: float, reach: float) -> np.ndarray:
    """``rest`` re-posed: tip on the ground ``ride`` below the hip, ``reach`` of ``length`` from it, knees up."""
    hip = rest[0]
    out = rest[-1] - hip
    out[1] = 0.0
    if np.linalg.norm(out) < 1e-6 * length:
        out = np.array([np.sign(hip[0]) or 1.0, 0.0, 0.0])
    out /= np.linalg.norm(out)
    dist = reach * length
    flat = float(np.sqrt(max(dist**2 - ride**2, 0.0)))
    target = hip + out * flat - np.array([0.0, ride, 0.0])
    n = len(rest)
    bones = np.linalg.norm(np.diff(rest, axis=0), axis=1)
    # Start from an arch over the straight line to the target, the knees up, bone lengths kept.
    s = np.concatenate([[0.0], np.cumsum(bones)]) / bones.sum()
    start = hip + (target - hip) * s[:, None] + np.array([0.0, 1.0, 0.0]) * (0.5 * length * np.sin(np.pi * s))[:, None]
    start = hip + np.vstack([[0.0, 0.0, 0.0], np.cumsum(_unit(np.diff(start, axis=0)) * bones[:, None], axis=0)])
    if n < 3:
        return start
    hint = hip + out * 0.5 * flat + np.array([0.0, length, 0.0])
    return solve_fabrik(start, target, hint).joints


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def walking_params(rests: list[np.ndarray], ride: float, hip_height: float, tuning: SetupTuning = SETUP_TUNING
                   ) -> dict[str, float]:
    """Body parameters for legs ``rests`` (rest chains, body frame) at ride height ``ride`` (m).

    ``hip_height``: how high the hips stand with the legs at full height (m),
    which sets the walking speed and the step time (a taller animal walks and
    steps in proportion, whatever crouch the IK needs).
    """
    reach = np.array([two_bone_reach(r) for r in rests])
    step_time = tuning.step_time_per_height * max(hip_height, 1e-6)
    return {
        "ride_height": round(float(ride), 6),
        "step_size": round(tuning.step_reach * float(reach.min()), 6),
        "step_speed": round(float(np.clip(1.0 / step_time, tuning.step_speed_min, tuning.step_speed_max)), 6),
        "step_height": round(tuning.step_lift * float(np.mean(reach)), 6),
        "movement_speed": round(tuning.speed_per_height * float(hip_height), 6),
        "realignment_threshold": round(tuning.realign_per_ride * float(ride), 6),
    }

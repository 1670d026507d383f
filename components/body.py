"""Body-entity components: parameters, pose, motion state and input."""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.core.columns import Field, Packed, finite_in_range
from ecs_loco.core.frames import body_rotation


def _intent(label: str, value: Any) -> float:
    return finite_in_range(-1.0, 1.0)(label, value)


class Body(Packed):
    """A creature's locomotion parameters (defaults of the thesis's Unity tool).

    Fields (all scalars; lengths in metres, speeds per second):

    - ``step_size`` (1.0, > 0): planted tip-to-target distance that starts a step;
    - ``step_height`` (0.5, >= 0): peak height of the step arc above the straight path;
    - ``step_speed`` (4.0, 0.1-50): a step lasts ``limb weight / step_speed`` seconds;
    - ``movement_speed`` (3.0 m/s, >= 0): body speed, divided by body weight;
    - ``turn_speed`` (3.0, 0.1-10): turn and speed smoothing time is ``body weight / turn_speed``;
    - ``turn_rate_deg`` (90.0 deg/s): yaw rate at full turn intent;
    - ``sprint_multiplier`` (2.0, 1-10): multiplies body speed *and* step rate while sprinting;
    - ``realignment_speed`` (25.0, 0.1-50): tilt and height easing rate, divided by body weight;
    - ``realignment_threshold`` (0.1 m, >= 0): a limb pair whose height difference is
      below this counts as level;
    - ``arc_half_width_deg`` (30.0): half-width of a blocked arc around a limiting direction;
    - ``ride_height`` (0.5 m): height of the body origin above the ground at rest;
    - ``stretch_limit`` (0.98): fraction of a leg's reach a planted leg may be stretched to;
      Movement slows the body rather than pass it, so planted feet never slide.

    - ``realign_mid_step`` (bool, True): the body rides its feet: every tick its
      height and tilt ease toward the plane fitted through its feet, planted and
      swinging, weighted by how planted they are (:mod:`ecs_loco.systems.gait`).
      Off, the thesis's rule (§3.6.2): the tilt follows the limb pairs only while
      every foot is planted, and the height the ground under the centre of mass.

    Beyond the thesis, each on by default and switchable at run time
    (``Simulation.set_params``), so the thesis's behaviour stays one switch away:

    - ``stable_lift`` (bool, True): a limb lifts only while the feet left planted
      keep the centre of mass inside their support polygon by a margin; waiting
      limbs queue, and the body is shifted over its support between steps;
    - ``stability_margin`` (0.05, 0-0.5): that margin, as a fraction of the body's
      footprint (the largest distance of a rest foot from the body origin on the
      ground plane), so creatures of every size keep the same proportion;
    - ``speed_gait`` (bool, True): duty factor and step timing follow speed;
    - ``adaptive_steps`` (bool, True): footholds are chosen by score, swings adapt
      to step-ups and drops, and the body slows where no good foothold lies ahead;
    - ``multi_joint_ik`` (bool, True): limbs of five or more joints (or that ask
      for it) are solved by the batched FABRIK solver instead of two-bone plus
      rigid inner joints;
    - ``joint_limits`` (bool, True): every solver respects the limbs' joint limits;
    - ``crawl`` (bool, True): a single body of exactly four limbs (with ``stable_lift``,
      at walking speed, not turning hard, not mostly strafing) walks a statically stable crawl, one
      leg in the air at a time in the order left hind, left fore, right hind,
      right fore relative to its direction of travel (:mod:`ecs_loco.systems.crawl`); no
      effect on other bodies.

    - ``climb`` (bool, False; the reference spider and centipede set it): the creature may walk
      on climbable mesh faces at any angle, walls and ceilings included
      (:mod:`ecs_loco.systems.climbing`). On a ``Terrain``, on faces marked not climbable and
      wherever no climbable face is ahead it walks exactly as a non-climber.

    ``starting_pattern`` (bool, default True) applies the thesis's initial target
    displacement (Appendix I/II) when the creature is set up.
    """

    __slots__ = ("starting_pattern",)

    step_size = Field(default=1.0, check=finite_in_range(0.0, 1e3, lo_open=True))
    step_height = Field(default=0.5, check=finite_in_range(0.0, 1e3))
    step_speed = Field(default=4.0, check=finite_in_range(0.1, 50.0))
    movement_speed = Field(default=3.0, check=finite_in_range(0.0, 1e3))
    turn_speed = Field(default=3.0, check=finite_in_range(0.1, 10.0))
    turn_rate_deg = Field(default=90.0, check=finite_in_range(0.0, 3600.0))
    sprint_multiplier = Field(default=2.0, check=finite_in_range(1.0, 10.0))
    realignment_speed = Field(default=25.0, check=finite_in_range(0.1, 50.0))
    realignment_threshold = Field(default=0.1, check=finite_in_range(0.0, 1e3))
    arc_half_width_deg = Field(default=30.0, check=finite_in_range(0.0, 180.0))
    ride_height = Field(default=0.5, check=finite_in_range(0.0, 1e3))
    stretch_limit = Field(default=0.98, check=finite_in_range(0.1, 1.0))
    realign_mid_step = Field(dtype=np.bool_, default=True)
    stable_lift = Field(dtype=np.bool_, default=True)
    stability_margin = Field(default=0.05, check=finite_in_range(0.0, 0.5))
    speed_gait = Field(dtype=np.bool_, default=True)
    adaptive_steps = Field(dtype=np.bool_, default=True)
    multi_joint_ik = Field(dtype=np.bool_, default=True)
    joint_limits = Field(dtype=np.bool_, default=True)
    crawl = Field(dtype=np.bool_, default=True)
    climb = Field(dtype=np.bool_, default=False)

    def __init__(self, *, starting_pattern: bool = True, **params: Any) -> None:
        super().__init__(**params)
        self.starting_pattern = bool(starting_pattern)


class Transform(Packed):
    """Pose of a body in the world.

    ``position`` (3,) world metres: the body origin (pelvis). ``yaw`` (rad):
    heading, the body faces (sin yaw, 0, cos yaw). ``pitch`` (rad, nose up
    positive) and ``roll`` (rad, right side down positive) tilt it in its own
    frame. ``rotation`` (3, 3) is body-to-world, ``R = Ry(yaw) @ Rx(-pitch) @
    Rz(roll)``, columns the body's left (+X), up (+Y) and forward (+Z) axes;
    the systems keep it in step with the angles every tick.
    """

    __slots__ = ()
    position = Field(shape=(3,))
    yaw = Field()
    pitch = Field()
    roll = Field()
    rotation = Field(shape=(3, 3))

    def __init__(self, position=(0.0, 0.0, 0.0), yaw: float = 0.0, pitch: float = 0.0, roll: float = 0.0) -> None:
        super().__init__(position=position, yaw=yaw, pitch=pitch, roll=roll)
        self.rotation = body_rotation(np.float64(self.yaw), np.float64(self.pitch), np.float64(self.roll))


class Motion(Packed):
    """Velocity state Movement integrates (world frame).

    ``velocity`` (3,) m/s over the ground plane; ``yaw_rate`` rad/s;
    ``speed_scale`` in [0, 1] is the last tick's slow-down so that no planted
    leg is over-stretched (1 = unhindered); ``blocked`` is True when the last
    input pointed into a blocked arc; ``foothold_scale`` in [0, 1] is the
    slow-down for poor footholds ahead (adaptive steps; 1 = none), eased over
    time so the body slows smoothly in front of an edge or a field of holes;
    ``rhythm`` in [0, 1) is the stride phase of the walk's rhythm (the root of
    a chain keeps its chain's; :mod:`ecs_loco.systems.stepping.rhythm`).
    """

    __slots__ = ()
    velocity = Field(shape=(3,))
    yaw_rate = Field()
    speed_scale = Field(default=1.0)
    blocked = Field(dtype=np.bool_, default=False)
    foothold_scale = Field(default=1.0)
    rhythm = Field()

    def __init__(self) -> None:
        super().__init__()


class MovementIntent(Packed):
    """What the player (or an AI) asks for, held until changed.

    ``forward`` (+1 forward, -1 back), ``strafe`` (+1 to the creature's right),
    ``turn`` (+1 turns to its own right), each in [-1, 1]; ``sprint`` bool.
    Input is body-relative but does not spin the body: only ``turn`` turns it.
    """

    __slots__ = ()
    forward = Field(check=_intent)
    strafe = Field(check=_intent)
    turn = Field(check=_intent)
    sprint = Field(dtype=np.bool_, default=False)

    def __init__(self, forward: float = 0.0, strafe: float = 0.0, turn: float = 0.0, sprint: bool = False) -> None:
        super().__init__(forward=forward, strafe=strafe, turn=turn, sprint=sprint)

"""The table of compiled twins: each numpy kernel, its twin, and the arguments the twin takes.

Imported by :mod:`ecs_loco.core` when numba is installed, after the kernel
modules (it imports them), so the dispatching kernels they export route to
the twins from then on. A row reads ``wire(reference, twin, applies)``: the
twin runs for the arguments ``applies`` accepts (all of them without it), the
reference for the rest. ``tests/test_jit.py`` runs every row against its
reference bit for bit; ``python -m ecs_loco.bench.twins`` times each row's saving.
"""

from __future__ import annotations

from ecs_loco.core import (
    anchor,
    arc,
    arclimit,
    chain,
    clearance,
    clip,
    foothold_score,
    follow,
    footing,
    frames,
    full_move,
    gait,
    heightfield,
    ik_pass,
    ik_solve,
    motion,
    reach,
    rhythm,
    schedule,
    short_move,
    support,
    sway,
    trigger,
    turning,
    vec,
)
from ecs_loco.core.compiled import anchor as anchor_twins
from ecs_loco.core.compiled import anchor_miss as anchor_miss_twins
from ecs_loco.core.compiled import arc as arc_twins
from ecs_loco.core.compiled import arclimit as arclimit_twins
from ecs_loco.core.compiled import chain as chain_twins
from ecs_loco.core.compiled import clearance as clearance_twins
from ecs_loco.core.compiled import clip as clip_twins
from ecs_loco.core.compiled import follow as follow_twins
from ecs_loco.core.compiled import foothold as foothold_twins
from ecs_loco.core.compiled import footing as footing_twins
from ecs_loco.core.compiled import frames as frames_twins
from ecs_loco.core.compiled import full_move as full_move_twins
from ecs_loco.core.compiled import gait as gait_twins
from ecs_loco.core.compiled import ik as ik_twins
from ecs_loco.core.compiled import ik_pass as ik_pass_twins
from ecs_loco.core.compiled import motion as motion_twins
from ecs_loco.core.compiled import reach as reach_twins
from ecs_loco.core.compiled import rhythm as rhythm_twins
from ecs_loco.core.compiled import schedule as schedule_twins
from ecs_loco.core.compiled import short_move as short_move_twins
from ecs_loco.core.compiled import support as support_twins
from ecs_loco.core.compiled import sway as sway_twins
from ecs_loco.core.compiled import terrain as terrain_twins
from ecs_loco.core.compiled import trigger as trigger_twins
from ecs_loco.core.compiled import turning as turning_twins
from ecs_loco.core.compiled import vec as vec_twins
from ecs_loco.core.compiled.vec import frozen_inputs
from ecs_loco.core.jit import wire

__all__: list[str] = []

# Rows and points.
wire(vec.distance, frozen_inputs(vec_twins.distance), vec_twins.rows3)
wire(vec.where_rows, vec_twins.where_rows, vec_twins.where_rows_applies)
wire(vec.all_equal, vec_twins.all_equal, vec_twins.all_equal_applies)
wire(frames.rotation_from_trig, frozen_inputs(frames_twins.rotation_from_trig), frames_twins.rotation_from_trig_applies)
wire(frames.transform_rows, frames_twins.transform_rows, frames_twins.transform_rows_applies)
wire(frames.transform_rows_many, frames_twins.transform_rows_many, frames_twins.transform_rows_many_applies)

# Legs: the two-bone solve, joint placement, reach.
wire(ik_solve.solve_rows, ik_twins.solve_rows, ik_twins.solve_rows_applies)
wire(chain.place_joints, chain_twins.place_joints, chain_twins.place_joints_applies)
wire(chain.place_joints_uniform, chain_twins.place_joints_uniform, chain_twins.place_joints_uniform_applies)
wire(ik_pass.two_bone_pass, ik_pass_twins.two_bone_pass, ik_pass_twins.two_bone_pass_applies)
wire(reach.max_fraction_in_annulus, reach_twins.max_fraction_in_annulus, reach_twins.max_fraction_in_annulus_applies)
wire(reach.leaves_reach, frozen_inputs(reach_twins.leaves_reach), reach_twins.leaves_reach_applies)
wire(reach.chain_fraction_in_annulus, reach_twins.chain_fraction_in_annulus,
     reach_twins.chain_fraction_in_annulus_applies)

# Stepping: the trigger, the arc.
wire(trigger.step_trigger, frozen_inputs(trigger_twins.step_trigger))
wire(rhythm.lift_plan, rhythm_twins.lift_plan, rhythm_twins.lift_plan_applies)
wire(arc.arc_point, arc_twins.arc_point, arc_twins.arc_point_applies)
wire(arc.path_samples, arc_twins.path_samples)

# Legs kept apart: bone-to-bone depths, and the pruned worst overlap of a foreseen step.
wire(clearance.chain_depth, clearance_twins.chain_depth, clearance_twins.chain_depth_applies)
wire(clearance.excess_overlap, clearance_twins.excess_overlap, clearance_twins.excess_overlap_applies)

# Balance: support margins, body tilt, centre of mass.
wire(support._margin, support_twins.margin)
wire(support._floor, support_twins.floor)
wire(gait.tilt_by_body, gait_twins.tilt_by_body, gait_twins.tilt_by_body_applies)
wire(gait.centre_of_mass, gait_twins.centre_of_mass)
wire(gait.fit_plane, gait_twins.fit_plane, gait_twins.fit_plane_applies)
wire(gait.feet_plane, gait_twins.feet_plane, gait_twins.feet_plane_applies)
wire(gait.shortened_change, gait_twins.shortened_change, gait_twins.shortened_change_applies)
wire(gait.settled_tilt, gait_twins.settled_tilt, gait_twins.settled_tilt_applies)
# A quadruped's lean over the feet that carry it (Gait's sway).
wire(sway.support_goal, sway_twins.support_goal, sway_twins.support_goal_applies)

# Movement: the asked motion, eased; following sections pulled after their leaders.
wire(motion.asked_motion, motion_twins.asked_motion)
wire(motion.eased_motion, motion_twins.eased_motion)
# The stability gate's strength at the asked speed (Movement, Gait and the gate ask it).
wire(schedule.asked_gate_strength, schedule_twins.asked_gate_strength, schedule_twins.asked_gate_strength_applies)
wire(schedule.move_screen, schedule_twins.move_screen, schedule_twins.move_screen_applies)
wire(follow.follow_leaders, follow_twins.follow_leaders, follow_twins.follow_leaders_applies)

# Movement's common case: single leaders moved in full, one loop each for the motion, the reach, the screen.
wire(full_move.full_motion, full_move_twins.full_motion, full_move_twins.full_motion_applies)
wire(full_move.full_reach, full_move_twins.full_reach, full_move_twins.full_reach_applies)
wire(full_move.margin_screen_clear, full_move_twins.margin_screen_clear, full_move_twins.margin_screen_clear_applies)
# ...the slide off a blocked arc (around numpy's arctangents), and a shortened move's hips and turn retry.
wire(arclimit.slide_walls, arclimit_twins.slide_walls, arclimit_twins.slide_walls_applies)
wire(arclimit.slide_kept, arclimit_twins.slide_kept, arclimit_twins.slide_kept_applies)
wire(short_move.hips_moved, short_move_twins.hips_moved, short_move_twins.hips_moved_applies)
wire(short_move.turn_kept, short_move_twins.turn_kept, short_move_twins.turn_kept_applies)

# Anchoring: targets, turning terms, foothold scores.
wire(footing.rest_targets, footing_twins.rest_targets)
wire(footing.led_targets, footing_twins.led_targets)
wire(footing.walk_leads, footing_twins.walk_leads)
wire(footing.fade_stagger, footing_twins.fade_stagger)
wire(turning.stagger_fade, turning_twins.stagger_fade)
wire(turning.turn_lead, turning_twins.turn_lead)
wire(turning.turn_lead_angle, turning_twins.turn_lead_angle)
wire(foothold_score._edge_on_rings, foothold_twins.edge_on_rings, foothold_twins.edge_on_rings_applies)
wire(foothold_score.foothold_product, foothold_twins.foothold_product)

# Anchoring's common case, each pass one compiled loop on a bare heightfield.
wire(anchor.place_targets, anchor_twins.place_targets, anchor_twins.place_targets_applies)
wire(anchor.score_targets, anchor_twins.score_targets, anchor_twins.score_targets_applies)
# ...and its ticks where some target found no foothold (moved in toward the hip, scored where it ends up).
wire(anchor.settle_missed, anchor_miss_twins.settle_missed, anchor_miss_twins.settle_missed_applies)

# The keyframe baseline: a clip's root and joints at each player's time.
wire(clip.play_root, clip_twins.play_root, clip_twins.play_root_applies)
wire(clip.play_joints, clip_twins.play_joints, clip_twins.play_joints_applies)

# The ground: heightfield lookups.
wire(heightfield._height, terrain_twins.height)
wire(heightfield._height_normal, terrain_twins.height_normal, terrain_twins.height_normal_applies)
wire(heightfield._tile_range, terrain_twins.tile_range, terrain_twins.tile_range_applies)
wire(heightfield._circles_to_probe, frozen_inputs(terrain_twins.circles_to_probe),
     terrain_twins.circles_to_probe_applies)


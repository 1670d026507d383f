"""Gait: centre of mass, body tilt and body height (thesis §3.6.1-3.6.2).

- Centre of mass: weighted mean of every weighted part, the body at its origin
  and each limb at the mean of its solved root, mid and tip, recomputed every
  tick from the current weights (the original froze the total at start and
  counted only some joints).
- Pitch comes only from front-hind pairs (same-side neighbours), roll only
  from left-right pairs (a limb and its opposite), measured between the feet's
  ground contacts (a stepping foot counts at its destination), each pair's angle measured
  in the body's yaw frame with its sign from body-frame coordinates, averaged
  with the pair's mean limb weight; a pair whose height difference is under
  ``realignment_threshold`` counts as level. Roll is measured with the pitch
  taken out, so feet out of step on a slope do not read as roll. No 45° cap,
  no rounding.
- The tilt eases toward that target only while all of the body's limbs are
  planted (thesis §3.6.2; ``Body.realign_mid_step`` lifts the rule), at rate
  ``realignment_speed / body weight``; the
  height eases toward ``ride_height`` above the ground under the centre of
  mass at the same rate, every tick.
- Neither change may stretch a planted leg past ``stretch_limit`` of its reach:
  where it would, the change is shortened for that body.
"""

from __future__ import annotations

import numpy as np

from components import Body, Limb, TipConstraint, Transform, Weight
from ecs_loco.core.gait import pair_tilt_cs, weighted_mean_by_group
from ecs_loco.core.reach import max_fraction_in_annulus
from systems.base import LocomotionSystem

#: A pair whose tips are closer than this along the tilt axis says nothing about it (m).
MIN_SPREAD = 1e-3


class Gait(LocomotionSystem):
    reads = (
        "Transform.*",
        "TipConstraint.position",
        "TipConstraint.planted",
        "Limb.root/mid/tip (last tick)",
        "Weight.value",
        "Body.realignment_speed",
        "Body.realignment_threshold",
        "Body.ride_height",
        "Body.stretch_limit",
        "Body.realign_mid_step",
    )
    writes = ("Transform.position (y)", "Transform.pitch", "Transform.roll", "Transform.rotation", "LocomotionWorld.com")

    def run(self, w) -> None:
        if w.B == 0:
            return
        T, P = w.body[Transform], w.body[Body]
        pos, yaw = T.position, T.yaw
        w.com = self._centre_of_mass(w)

        # Ground contacts only: a foot in the air counts where it will land.
        anchors = w.anchors() if w.L else np.zeros((0, 3))
        # Sines of each body's angles once, gathered per pair (a spider has ten pairs).
        yaw_cs = (np.cos(yaw), np.sin(yaw))
        pitch_t = self._tilt(w, anchors, yaw_cs, w.pitch_pairs, "pitch")
        roll_t = self._tilt(w, anchors, yaw_cs, w.roll_pairs, "roll", (np.cos(pitch_t), np.sin(pitch_t)))
        tc = w.limb[TipConstraint]
        lb = w.limb_body
        in_air = np.bincount(lb, weights=(~tc.planted).astype(float), minlength=w.B)
        alpha = 1.0 - np.exp(-w.dt * P.realignment_speed / w.body_weight())
        settle = np.where((in_air == 0) | P.realign_mid_step, alpha, 0.0)
        pitch1 = T.pitch + (pitch_t - T.pitch) * settle
        roll1 = T.roll + (roll_t - T.roll) * settle

        ground, hit = w.terrain.ground_at(w.com[:, 0], w.com[:, 2])
        y1 = np.where(hit, pos[:, 1] + (ground + P.ride_height - pos[:, 1]) * alpha, pos[:, 1])

        scale = np.ones(w.B)
        p1 = pos.copy()
        p1[:, 1] = y1
        R1 = w.body_rotation(yaw, pitch1, roll1)
        if w.L:
            R0 = w.body_rotation(yaw, T.pitch, T.roll)
            r_min, r_max = w.reach_band(P.stretch_limit[lb])
            t = max_fraction_in_annulus(w.hips(pos, R0), w.hips(p1, R1), anchors, r_min, r_max)
            np.minimum.at(scale, lb, t)
        # A change not shortened lands exactly on its target values (and on the
        # rotation and hips already computed for them).
        whole = scale >= 1.0
        T.pitch[:] = np.where(whole, pitch1, T.pitch + (pitch1 - T.pitch) * scale)
        T.roll[:] = np.where(whole, roll1, T.roll + (roll1 - T.roll) * scale)
        pos[:, 1] = np.where(whole, y1, pos[:, 1] + (y1 - pos[:, 1]) * scale)
        T.rotation[:] = R1 if whole.all() else w.body_rotation(yaw, T.pitch, T.roll)

    @staticmethod
    def _centre_of_mass(w) -> np.ndarray:
        T = w.body[Transform]
        wb = w.body[Weight].value
        if w.L:
            limb = w.limb[Limb]
            parts = (limb.root + limb.mid + limb.tip) / 3.0
            sums, total = weighted_mean_by_group(parts, w.limb[Weight].value, w.limb_body, w.B)
        else:
            sums, total = np.zeros((w.B, 3)), np.zeros(w.B)
        sums = sums + wb[:, None] * T.position
        total = total + wb
        ok = total > 0
        return np.where(ok[:, None], sums / np.where(ok, total, 1.0)[:, None], T.position)

    @staticmethod
    def _tilt(w, anchors: np.ndarray, yaw_cs, pairs: np.ndarray, axis: str, pitch_cs=None) -> np.ndarray:
        """Weighted mean pair angle per body; 0 for bodies with no informative pair.

        ``yaw_cs``, ``pitch_cs``: ``(cos, sin)`` of each body's yaw and (for roll) target pitch.
        """
        if len(pairs) == 0:
            return np.zeros(w.B)
        a, b, body = pairs[:, 0], pairs[:, 1], pairs[:, 2]
        # (A centipede section's pairs reach into the next section, whose feet may be mid-step.)
        threshold = w.body[Body].realignment_threshold[body]
        angle, spread = pair_tilt_cs(
            anchors[a], anchors[b], yaw_cs[0][body], yaw_cs[1][body], axis, threshold,
            None if pitch_cs is None else (pitch_cs[0][body], pitch_cs[1][body]),
        )
        wl = w.limb[Weight].value
        weight = 0.5 * (wl[a] + wl[b]) * (spread > MIN_SPREAD)
        num = np.bincount(body, weights=angle * weight, minlength=w.B)
        den = np.bincount(body, weights=weight, minlength=w.B)
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)

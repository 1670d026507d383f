"""Realism you can measure, per creature, since it spawned.

:class:`MetricsRecorder` looks at the world after every tick, batched over
every limb and body, and accumulates per creature:

- ``foot_skate_max_m``: largest movement of a drawn tip between two ticks in
  which it stayed planted (0 means planted feet never slide);
- ``penetration_max_m``: deepest joint below the walkable ground under it;
- ``float_max_m``: highest planted tip above the ground under it;
- ``stability_margin_min_m`` and ``stable_fraction``: signed distance of the
  centre of mass (on the ground plane) inside the support polygon of the
  planted tips, its minimum and the fraction of ticks where it is positive;
- ``neighbour_violations``: ticks in which some limb and its opposite were
  both in the air;
- ``reach_error_max_m``: tip-to-goal distance after IK where the goal was reachable;
- ``tilt_error_median_deg``: angle between the body's up axis and the normal
  of the ground plane under its feet (fitted to the ground below its tips),
  median over ticks;
- ``limb_contact_ticks`` and ``limb_contact_depth_max_m``: ticks in which
  two bones of different legs of the creature came closer than the sum of
  their radii (``Limb.bone_radii``: the capsules drawn around them touched),
  and the deepest such overlap (:mod:`ecs_loco.core.clearance`);
- on a ground of meshes (one that answers ``raycast``, :class:`ecs_loco.MeshGround`)
  penetration and float are distances to the surface along its normal:
  penetration a joint's distance to the nearest face it lies behind, float a
  planted tip's height over the surface cast along the body's down from a
  leg's reach over the body, and the tilt error
  is measured against the plane of the surface under the feet in the body's
  frame (:func:`ecs_loco.metrics_ground.surface_depth`); on a heightfield they are
  the vertical gaps and the fit of heights described above;
- ``progress_m``: ground distance the head covered along its path smoothed
  over about a stride, so the sway of a step is not progress (see
  :data:`PATH_STAGES`); ``commanded_m``: distance the intent asked for (speed
  after weight and sprint, times |intent|, times time).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.components import Body, Limb, MovementIntent, TipConstraint, Transform, Weight
from ecs_loco.core.clearance import bone_pairs, capsule_depth
from ecs_loco.core.support import support_margin
from ecs_loco.core.vec import dot, norm
from ecs_loco.metrics_ground import ground_normals, joint_depth, surface_depth, surface_normals
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.walls import casts_rays


METRIC_KEYS = (
    "foot_skate_max_m",
    "penetration_max_m",
    "float_max_m",
    "stability_margin_min_m",
    "stable_fraction",
    "neighbour_violations",
    "reach_error_max_m",
    "tilt_error_median_deg",
    "limb_contact_ticks",
    "limb_contact_depth_max_m",
    "progress_m",
    "commanded_m",
)

#: Tilt error histogram: bins of this many degrees up to TILT_MAX_DEG (the last bin holds the rest).
TILT_BIN_DEG = 0.05
TILT_MAX_DEG = 90.0


#: The head's ground path is smoothed by this many first-order low-pass stages in a row, each with a time
#: constant of ``1 / PATH_STAGES`` of the stride period: together they lag about one stride, take a sway at
#: the stride's frequency down to a twelfth (at twice it, to an eightieth) and shorten a turn little (a
#: circle walked in eight strides keeps 90 % of its length). ``progress_m`` is the length of the smoothed
#: path plus the straight distance from its end to where the head is now.
PATH_STAGES = 3
#: Longest stride period the smoothing assumes (s). The stride period is measured as the time so far
#: times the head's limb count over their lift-offs so far; a creature standing still makes it grow.
PATH_STRIDE_MAX_S = 4.0

#: The running sums and extremes each creature carries between ticks (what a snapshot saves):
#: ``lifts`` counts lift-offs; ``path_x<k>``, ``path_z<k>`` are the ground position after smoothing stage k;
#: ``head_x``, ``head_z`` where the head stood after the last tick.
ACCUMULATORS = ("ticks", "skate", "pen", "float", "margin_min", "stable", "violations", "reach", "progress", "commanded",
                "lifts", *(f"path_{a}{k}" for k in range(1, PATH_STAGES + 1) for a in "xz"), "head_x", "head_z",
                "contact_ticks", "contact_depth")
#: The accumulators that are ground positions, and the axis (x 0, z 2) of each (a teleport carries them).
_PATH_AXIS = {f: 0 if f.startswith(("path_x", "head_x")) else 2 for f in ACCUMULATORS if f.startswith(("path_", "head_"))}
#: Bins of the tilt error histogram.
TILT_BINS = int(TILT_MAX_DEG / TILT_BIN_DEG) + 1


class _Acc:
    """Accumulators of one creature, kept across repacks."""

    __slots__ = ACCUMULATORS + ("tilt",)

    def __init__(self) -> None:
        for f in ACCUMULATORS:
            setattr(self, f, 0.0)
        self.margin_min = np.inf
        self.tilt = np.zeros(TILT_BINS, np.int64)


class MetricsRecorder:
    """Accumulates the metrics of every registered creature, one batched pass per tick."""

    def __init__(self, world: LocomotionWorld) -> None:
        self.world = world
        self._creatures: dict[int, tuple[tuple[int, ...], tuple[int, ...]]] = {}
        self._acc: dict[int, _Acc] = {}
        self._generation = -1
        self._prev_tip: np.ndarray | None = None
        self._prev_planted: np.ndarray | None = None

    def add(self, key: int, bodies: tuple[int, ...], limbs: tuple[int, ...]) -> None:
        self._flush()
        self._creatures[key] = (bodies, limbs)
        self._acc[key] = _Acc()
        self._generation = -1

    def remove(self, key: int) -> None:
        self._flush()
        self._creatures.pop(key, None)
        self._acc.pop(key, None)
        self._generation = -1

    def update(self, key: int, bodies: tuple[int, ...], limbs: tuple[int, ...]) -> None:
        """A creature's entities changed (a limb removed); its accumulators carry on."""
        self._flush()
        self._creatures[key] = (bodies, limbs)
        self._generation = -1

    def moved(self, key: int, limb_rows: np.ndarray, d: npt.ArrayLike, head: npt.ArrayLike | None = None) -> None:
        """A creature was carried (a teleport, a moving platform): not skate, not progress.

        ``d`` is the carry of its feet, ``(3,)`` for all or one row per limb
        ``(len(limb_rows), 3)``; ``head`` ``(3,)`` its head's (default ``d``,
        which must then be ``(3,)``).
        """
        d = np.asarray(d, np.float64)
        h = d if head is None else np.asarray(head, np.float64)
        if h.shape != (3,):
            raise ValueError(f"head must be the head's carry (3,) when d is per limb, got head={head!r}")
        keys = getattr(self, "_keys", [])
        # The smoothed path is carried with it, wherever its running values live now.
        if key in keys:
            c = keys.index(key)
            for f, axis in _PATH_AXIS.items():
                self._work[f][c] += h[axis]
        elif key in self._acc:
            a = self._acc[key]
            for f, axis in _PATH_AXIS.items():
                setattr(a, f, getattr(a, f) + h[axis])
        if self._prev_tip is None or self._generation != self.world.generation or key not in keys:
            return
        self._prev_tip[limb_rows] += d

    def state(self) -> dict:
        """Everything the recorder carries between ticks, as copies (for a snapshot)."""
        self._flush()
        current = self._generation == self.world.generation and self._prev_tip is not None
        return {
            "acc": {k: ({f: getattr(a, f) for f in ACCUMULATORS}, a.tilt.copy()) for k, a in self._acc.items()},
            "prev": (self._prev_tip.copy(), self._prev_planted.copy()) if current else None,
        }

    def set_state(self, state: dict) -> None:
        """Restore :meth:`state` onto the same creatures (added again, in the same order, after a repack)."""
        self._keys = []  # nothing indexed yet: the next _flush must not overwrite what is set here
        for k, (values, tilt) in state["acc"].items():
            a = self._acc[k]
            for f in ACCUMULATORS:
                setattr(a, f, values[f])
            a.tilt = np.array(tilt, np.int64)
        self._index()
        if state["prev"] is not None:
            tip, planted = state["prev"]
            self._prev_tip, self._prev_planted = tip.copy(), planted.copy()

    def _flush(self) -> None:
        """Write the working arrays of the indexed creatures back to their accumulators."""
        keys = getattr(self, "_keys", [])
        for c, k in enumerate(keys):
            a = self._acc.get(k)
            if a is None:
                continue
            for f in ACCUMULATORS:
                setattr(a, f, float(self._work[f][c]))
            a.tilt = self._work_tilt[c].copy()

    def _index(self) -> None:
        self._flush()
        w = self.world
        keys = [k for k, (bodies, _) in self._creatures.items() if all(b in w.body_row for b in bodies)]
        self._keys = keys
        C = len(keys)
        nmax = max((len(self._creatures[k][1]) for k in keys), default=1)
        self._limb_rows = np.full((C, max(nmax, 1)), -1, np.int64)
        self._body_creature = np.full(w.B, -1, np.int64)
        self._limb_creature = np.full(w.L, -1, np.int64)
        self._head_rows = np.zeros(C, np.int64)
        # The stride is timed by the head's own legs (it is the head's path that is measured), by all the
        # creature's legs where the head has none.
        self._stride_limb = np.zeros(w.L, bool)
        self._stride_limbs = np.ones(C)
        for c, k in enumerate(keys):
            bodies, limbs = self._creatures[k]
            rows = [w.limb_row[e] for e in limbs]
            self._limb_rows[c, : len(rows)] = rows
            self._limb_creature[rows] = c
            for b in bodies:
                self._body_creature[w.body_row[b]] = c
            self._head_rows[c] = w.body_row[bodies[0]]
            own = [r for r in rows if w.limb_body[r] == self._head_rows[c]] or rows
            self._stride_limb[own] = True
            self._stride_limbs[c] = max(len(own), 1)
        self._pairs = bone_pairs(self._limb_creature, w.joint_count - 1)
        self._work = {f: np.array([getattr(self._acc[k], f) for k in keys], np.float64) for f in ACCUMULATORS}
        self._work_tilt = np.array([self._acc[k].tilt for k in keys], np.int64).reshape(C, TILT_BINS)
        self._generation = w.generation
        self._prev_tip = None
        self._prev_planted = None

    def record(self) -> None:
        """Look at the world once, right after a tick."""
        w = self.world
        if self._generation != w.generation:
            self._index()
        C = len(self._keys)
        if C == 0:
            return
        terrain = w.terrain
        limb, tc = w.limb[Limb], w.limb[TipConstraint]
        T, P, I = w.body[Transform], w.body[Body], w.body[MovementIntent]
        lc, bc = self._limb_creature, self._body_creature
        tip = limb.tip
        planted = tc.planted
        has_limb = lc >= 0
        has_body = bc >= 0

        def cmax(values, groups, mask):
            out = np.zeros(C)
            sel = mask & (groups >= 0)
            np.maximum.at(out, groups[sel], values[sel])
            return out

        if self._prev_tip is not None:
            still = planted & self._prev_planted
            skate = np.where(still, norm(tip - self._prev_tip), 0.0)
        else:
            skate = np.zeros(w.L)
        skate_c = cmax(skate, lc, has_limb)

        joints = w.joints
        flat = joints.reshape(-1, 3)
        meshes = casts_rays(terrain)  # a mesh ground: measured along surface normals
        if meshes:
            below = joint_depth(w, joints)
            tip_depth, tip_hit, tip_normal, tip_surface = surface_depth(w, tip, np.arange(w.L))
            above = np.where(planted & tip_hit, -tip_depth, 0.0)
        else:
            # The surface under each leg, cast from a leg's reach over its body (as the feet find their
            # ground): a bridge overhead is not ground it sinks into.
            body_y = T.position[w.limb_body, 1] + w.reach
            g, hit = terrain.ground_at(flat[:, 0], flat[:, 2], below=np.repeat(body_y, joints.shape[1]))
            below = np.where(hit, g - flat[:, 1], 0.0).reshape(joints.shape[:2]).max(axis=1)
            gt, hit_t = terrain.ground_at(tip[:, 0], tip[:, 2], below=body_y)
            above = np.where(planted & hit_t, tip[:, 1] - gt, 0.0)
        pen_c = cmax(np.maximum(below, 0.0), lc, has_limb)
        float_c = cmax(np.maximum(above, 0.0), lc, has_limb)

        goal = tc.position
        d = norm(goal - limb.root)
        reachable = (d <= w.reach) & (d >= w.min_reach)
        reach_c = cmax(np.where(reachable, norm(tip - goal), 0.0), lc, has_limb)

        opp_air = ~planted & ~planted[w.opposite]
        viol_c = cmax(opp_air.astype(float), lc, has_limb) > 0

        # Support polygon of each creature's planted tips around its centre of mass.
        rows = self._limb_rows
        valid = rows >= 0
        r = np.maximum(rows, 0)
        pts = tip[r][:, :, [0, 2]]
        mask = valid & planted[r]
        wb = w.body[Weight].value
        wl = w.limb[Weight].value
        body_total = wb + np.bincount(w.limb_body, weights=wl, minlength=w.B)
        num = np.zeros((C, 3))
        den = np.zeros(C)
        np.add.at(num, bc[has_body], w.com[has_body] * body_total[has_body, None])
        np.add.at(den, bc[has_body], body_total[has_body])
        head_pos = T.position[self._head_rows]
        com = np.where((den > 0)[:, None], num / np.maximum(den, 1e-12)[:, None], head_pos)
        margin = support_margin(pts, mask, com[:, [0, 2]])

        # Tilt against the ground plane under the feet: a least-squares plane
        # through the walkable ground below every tip of each body section.
        n = surface_normals(w, tip_surface, tip_normal, tip_hit) if meshes else ground_normals(w, tip)
        up = T.rotation[:, :, 1]
        tilt = np.degrees(np.arccos(np.clip(dot(n, up), -1.0, 1.0)))
        tilt_c = np.zeros(C)
        cnt = np.zeros(C)
        np.add.at(tilt_c, bc[has_body], tilt[has_body])
        np.add.at(cnt, bc[has_body], 1.0)
        tilt_c = tilt_c / np.maximum(cnt, 1.0)
        bins = np.minimum((tilt_c / TILT_BIN_DEG).astype(np.int64), int(TILT_MAX_DEG / TILT_BIN_DEG))

        h = self._head_rows
        head_xz = T.position[h][:, [0, 2]]
        if self._prev_planted is not None:
            timed = has_limb & self._stride_limb
            lifts_c = np.bincount(lc[timed], weights=(self._prev_planted & ~planted)[timed], minlength=C)
        else:
            lifts_c = np.zeros(C)
        intent = np.minimum(np.hypot(I.forward[h], I.strafe[h]), 1.0)
        least = w.tuning.world.min_weight
        speed = P.movement_speed[h] / np.maximum(wb[h], least) * np.where(I.sprint[h], P.sprint_multiplier[h], 1.0)
        commanded = speed * intent * w.dt

        contact_c = self._contact_depth(w, C)

        acc = self._work
        acc["ticks"] += 1.0
        acc["contact_ticks"] += contact_c > 0.0
        np.maximum(acc["contact_depth"], contact_c, out=acc["contact_depth"])
        np.maximum(acc["skate"], skate_c, out=acc["skate"])
        np.maximum(acc["pen"], pen_c, out=acc["pen"])
        np.maximum(acc["float"], float_c, out=acc["float"])
        np.maximum(acc["reach"], reach_c, out=acc["reach"])
        np.minimum(acc["margin_min"], margin, out=acc["margin_min"])
        acc["stable"] += margin > 0
        acc["violations"] += viol_c
        acc["commanded"] += commanded
        acc["lifts"] += lifts_c
        self._smooth_path(head_xz, w.dt)
        self._work_tilt[np.arange(C), bins] += 1

        self._prev_tip = tip.copy()
        self._prev_planted = planted.copy()

    def _smooth_path(self, head_xz: np.ndarray, dt: float) -> None:
        """Carry the head's ground position ``(C, 2)`` through the smoothing stages; add the smoothed step to progress.

        Runs after ``ticks`` counted this tick. The stride period is the time so far times the head's limb
        count over their lift-offs so far (all of it before the first lift-off), at most :data:`PATH_STRIDE_MAX_S`.
        """
        acc = self._work
        first = acc["ticks"] == 1.0
        elapsed = acc["ticks"] * dt
        stride = np.clip(elapsed * self._stride_limbs / np.maximum(acc["lifts"], 1.0), dt, PATH_STRIDE_MAX_S)
        a = -np.expm1(-dt * PATH_STAGES / stride)
        src_x, src_z = head_xz[:, 0], head_xz[:, 1]
        for k in range(1, PATH_STAGES + 1):
            fx, fz = acc[f"path_x{k}"], acc[f"path_z{k}"]
            # A creature's first tick seeds every stage at where it stands.
            fx[first], fz[first] = src_x[first], src_z[first]
            nx, nz = fx + (src_x - fx) * a, fz + (src_z - fz) * a
            if k == PATH_STAGES:
                acc["progress"] += np.hypot(nx - fx, nz - fz)
            fx[:], fz[:] = nx, nz
            src_x, src_z = nx, nz
        acc["head_x"][:], acc["head_z"][:] = head_xz[:, 0], head_xz[:, 1]

    def _contact_depth(self, w: LocomotionWorld, C: int) -> np.ndarray:
        """``(C,)`` m: each creature's deepest overlap this tick of two bones of different legs (0 for none)."""
        la, ka, lb, kb = self._pairs
        out = np.zeros(C)
        if len(la) == 0:
            return out
        J = w.joints
        r = w.bone_radii
        depth = capsule_depth(J[la, ka], J[la, ka + 1], r[la, ka], J[lb, kb], J[lb, kb + 1], r[lb, kb])
        np.maximum.at(out, self._limb_creature[la], np.maximum(depth, 0.0))
        return out

    def result(self, key: int) -> dict[str, float]:
        """The metrics of one creature as a dict keyed by :data:`METRIC_KEYS`."""
        self._flush()
        a = self._acc[key]
        if a.ticks:
            cum = np.cumsum(a.tilt)
            median_bin = int(np.searchsorted(cum, (a.ticks + 1) / 2.0))
            tilt_med = (median_bin + 0.5) * TILT_BIN_DEG
        else:
            tilt_med = 0.0
        return {
            "foot_skate_max_m": float(a.skate),
            "penetration_max_m": float(a.pen),
            "float_max_m": float(a.float),
            "stability_margin_min_m": float(a.margin_min) if a.ticks else 0.0,
            "stable_fraction": a.stable / a.ticks if a.ticks else 1.0,
            "neighbour_violations": int(a.violations),
            "reach_error_max_m": float(a.reach),
            "tilt_error_median_deg": float(tilt_med),
            "limb_contact_ticks": int(a.contact_ticks),
            "limb_contact_depth_max_m": float(a.contact_depth),
            # The smoothed path lags about a stride: the straight rest of the way to the head counts too.
            "progress_m": float(a.progress + np.hypot(a.head_x - getattr(a, f"path_x{PATH_STAGES}"),
                                                      a.head_z - getattr(a, f"path_z{PATH_STAGES}"))),
            "commanded_m": float(a.commanded),
            "ticks": int(a.ticks),
        }

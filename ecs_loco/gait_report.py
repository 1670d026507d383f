"""``python -m ecs_loco gait``: gaits measured the way biologists measure them, from the recorded poses.

A creature walks straight ahead on flat ground at each speed asked; every
tick its pose is recorded (which feet are planted, where the body and hips
are). From the touch-down and lift-off ticks of every foot
(:func:`footfalls`) :func:`measure_gait` finds the stride period, each foot's
duty factor (the share of a stride it is on the ground), its phase (the share
of a stride by which its touch-down follows the reference foot's, Hildebrand's
measure), the stride length, the speed, the hip height and the Froude number
``v² / (g·h)`` with Alexander's predicted relative stride ``2.3·Fr^0.3``.
:func:`footfall_diagram` draws Hildebrand's footfall diagram (one row per
foot, a bar for each stance) and the command writes one PNG per creature and
speed, and one JSON file with every number.

The reference foot is the hindmost left foot: Hildebrand's left hind.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass
from collections.abc import Callable
from typing import Any

import numpy as np

from ecs_loco.cli import output_dir, plain
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import REFERENCE_CREATURES, CreatureSpec
from ecs_loco.extras import MissingExtraError, require
from ecs_loco.gltf import load_gltf
from ecs_loco.simulation import Simulation

__all__ = ["GRAVITY", "DEFAULT_SPEEDS", "GaitRecord", "Speed", "footfall_diagram", "footfalls", "main",
           "measure_gait", "parse_speed", "record_gait", "reference_foot", "reference_foot_of", "report"]

#: Standard gravity (m/s²) of the Froude number.
GRAVITY = 9.81
#: The speeds ``python -m ecs_loco gait`` walks at by default: forward intents, then a sprint.
DEFAULT_SPEEDS = ("0.25", "0.5", "1", "sprint")


@dataclass(frozen=True, slots=True)
class Speed:
    """A speed asked of a creature: its ``forward`` intent in (0, 1] and whether it sprints."""

    forward: float
    sprint: bool = False

    @property
    def label(self) -> str:
        """``"sprint"`` or the forward intent, for file names and tables."""
        return "sprint" if self.sprint else f"{self.forward:g}"


def parse_speed(text: str) -> Speed:
    """A :class:`Speed` from ``"sprint"`` (forward 1, sprinting) or a forward intent in (0, 1] such as ``"0.5"``.

    Raises ``ValueError`` naming the text otherwise.
    """
    if not isinstance(text, str):
        raise TypeError(f"speed must be a str, got {text!r}")
    if text.strip().lower() == "sprint":
        return Speed(1.0, True)
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"speed must be a forward intent in (0, 1] or 'sprint', got {text!r}") from None
    if not (0.0 < value <= 1.0):
        raise ValueError(f"speed must be a forward intent in (0, 1] or 'sprint', got {text!r}")
    return Speed(value)


@dataclass(frozen=True, eq=False)
class GaitRecord:
    """The poses of one walk: ``planted`` ``(T, L)`` bool per tick and foot (spec limb order), ``body`` ``(T, 3)``
    the head section's world position (m), ``hip_height`` ``(T,)`` the mean height of the hips above the ground
    under them (m), ``dt`` the tick (s), ``names`` and ``sides`` ``(L,)`` the limbs' names and sides, ``rank``
    ``(L,)`` each limb's rank along its side counted from the front (0 the foremost), ``creature`` the spec's name
    and ``speed`` the speed asked."""

    planted: np.ndarray
    body: np.ndarray
    hip_height: np.ndarray
    dt: float
    names: tuple[str, ...]
    sides: tuple[str, ...]
    rank: tuple[int, ...]
    creature: str
    speed: Speed


def footfalls(planted: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per foot, ``(touch_downs, lift_offs)``: the ticks ``(k,)`` at which it goes down and comes up.

    ``planted`` ``(T, L)`` bool. A touch-down tick is the first tick planted
    after one in the air, a lift-off tick the first in the air after one
    planted; the first tick starts neither. Raises ``ValueError`` for a
    ``planted`` that is not two-dimensional.
    """
    p = np.asarray(planted, dtype=bool)
    if p.ndim != 2:
        raise ValueError(f"planted must have shape (T, L), got {p.shape}")
    change = p[1:].astype(np.int8) - p[:-1].astype(np.int8)
    return [(np.flatnonzero(change[:, i] > 0) + 1, np.flatnonzero(change[:, i] < 0) + 1) for i in range(p.shape[1])]


def _circular_mean(phases: np.ndarray) -> tuple[float, float]:
    """``(mean, r)`` of phases in strides (0..1): their circular mean in [0, 1) and the resultant length in [0, 1]."""
    if len(phases) == 0:
        return math.nan, 0.0
    z = np.exp(2j * np.pi * np.asarray(phases, dtype=np.float64)).mean()
    return float(np.mod(np.angle(z) / (2.0 * np.pi), 1.0)), float(abs(z))


def _relative_phases(events: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Phases ``(k,)`` of ``events`` (ticks) within the reference's strides, each folded by its own stride."""
    if len(reference) < 2:
        return np.zeros(0)
    k = np.searchsorted(reference, events, side="right") - 1
    ok = (k >= 0) & (k < len(reference) - 1)
    k, e = k[ok], events[ok]
    return (e - reference[k]) / (reference[k + 1] - reference[k])


def measure_gait(record: GaitRecord) -> dict[str, Any]:
    """The gait of ``record`` as numbers (a dict that JSON can hold).

    Over the whole reference strides in the record (from the reference foot's
    first touch-down to its last): ``stride_s`` the median interval between
    two touch-downs of one foot, over all feet; ``speed_mps`` the body's
    ground speed; ``stride_m`` the distance it covers in a stride;
    ``hip_height_m`` the mean hip height; ``froude`` ``v²/(g·h)``;
    ``relative_stride`` ``stride_m / hip_height_m`` and ``alexander_stride``
    ``2.3·Fr^0.3``; ``duty`` the mean duty factor. Per foot (``feet``, spec
    order): its ``duty`` and its touch-down ``phase`` relative to the
    reference foot's (circular mean, in strides, 0..1) with ``phase_r``, the
    resultant length of those phases (1: every stride alike). A record with
    fewer than two reference touch-downs has no strides: NaN numbers.
    """
    planted = np.asarray(record.planted, dtype=bool)
    T, L = planted.shape
    falls = footfalls(planted)
    ref = reference_foot(record)
    ref_down = falls[ref][0]
    out: dict[str, Any] = {"creature": record.creature, "forward": record.speed.forward, "sprint": record.speed.sprint,
                           "reference": record.names[ref], "ticks": int(T), "dt": record.dt}
    if len(ref_down) < 2:
        lo, hi = 0, T
    else:
        lo, hi = int(ref_down[0]), int(ref_down[-1])
    window = planted[lo:hi] if hi > lo else planted
    intervals = np.concatenate([np.diff(d) for d, _ in falls]) if L else np.zeros(0)
    stride_s = float(np.median(intervals)) * record.dt if len(intervals) else math.nan
    seconds = max(hi - lo, 1) * record.dt
    moved = record.body[min(hi, T - 1)] - record.body[lo]
    speed = float(np.hypot(moved[0], moved[2])) / seconds
    h = float(np.mean(record.hip_height[lo:hi + 1]))
    froude = speed * speed / (GRAVITY * h) if h > 0 else math.nan
    stride_m = speed * stride_s
    feet = []
    for i in range(L):
        down, up = falls[i]
        phase, r = _circular_mean(_relative_phases(down, ref_down))
        lift, lift_r = _circular_mean(_relative_phases(up, ref_down))
        feet.append({"name": record.names[i], "side": record.sides[i], "rank": record.rank[i],
                     "duty": float(window[:, i].mean()), "phase": phase, "phase_r": r, "lift_phase": lift,
                     "steps": int(len(down))})
    out.update(
        stride_s=stride_s, speed_mps=speed, stride_m=stride_m, hip_height_m=h, froude=froude,
        relative_stride=stride_m / h if h > 0 else math.nan,
        alexander_stride=2.3 * froude**0.3 if froude == froude else math.nan,
        duty=float(window.mean()) if window.size else math.nan,
        most_in_air=int((~planted[lo:hi]).sum(axis=1).max()) if hi > lo else 0,
        feet=feet,
    )
    return out


def reference_foot(record: GaitRecord) -> int:
    """Index of the reference foot of ``record``: :func:`reference_foot_of` its sides and ranks."""
    return reference_foot_of(record.sides, record.rank)


def reference_foot_of(sides: tuple[str, ...], rank: tuple[int, ...]) -> int:
    """Index of the hindmost left foot (the highest ``rank`` of the ``sides`` ``"left"``; 0 with none on the left)."""
    left = [i for i, s in enumerate(sides) if s == "left"]
    if not left:
        return 0
    return max(left, key=lambda i: rank[i])


def record_gait(creature: str | CreatureSpec, speed: Speed, seconds: float = 6.0, warmup: float = 2.0,
                seed: int = 0, params: dict[str, Any] | None = None) -> GaitRecord:
    """Walk ``creature`` straight ahead on flat ground at ``speed`` and record its poses for ``seconds`` (s).

    ``warmup`` seconds come first (getting up to speed), not recorded;
    ``params`` are set on the body (``Simulation.set_params``). Raises
    ``ValueError`` for a non-positive ``seconds`` or negative ``warmup``.
    """
    if not isinstance(speed, Speed):
        raise TypeError(f"speed must be a Speed, got {speed!r}")
    if not (seconds > 0.0 and math.isfinite(seconds)):
        raise ValueError(f"seconds must be a finite number > 0, got {seconds!r}")
    if not (warmup >= 0.0 and math.isfinite(warmup)):
        raise ValueError(f"warmup must be a finite number >= 0, got {warmup!r}")
    sim = Simulation(Terrain.flat(400.0), seed=seed, record_metrics=False)
    try:
        body = sim.spawn(creature, z=-150.0)
        if params:
            sim.set_params(body, **params)
        sim.drive(body, forward=speed.forward, sprint=speed.sprint)
        sim.run(warmup)
        limbs = sim.limbs(body)
        spec = sim.spec(body)
        names, sides, ranks = tuple(l.name for l in limbs), tuple(l.side for l in limbs), _ranks(spec, limbs)
        ref = reference_foot_of(sides, ranks)
        ticks = max(int(round(seconds / sim.dt)), 2)
        planted, pos, hip = [], [], []
        # A slow gait's stride can outlast the seconds asked: walk on (up to three times as
        # long) until the reference foot has put down three times, two whole strides.
        while len(planted) < ticks or (len(planted) < 3 * ticks and len(footfalls(np.array(planted))[ref][0]) < 3):
            sim.step(1)
            pose = sim.pose(body)
            planted.append(pose.planted)
            pos.append(pose.body_position)
            hips = np.array([j[0] for j in pose.joints])
            g, hit = sim.terrain.ground_at(hips[:, 0], hips[:, 2])
            hip.append(float(np.mean(hips[:, 1] - np.where(hit, g, 0.0))))
        return GaitRecord(np.array(planted), np.array(pos), np.array(hip), sim.dt, names, sides, ranks, spec.name,
                          speed)
    finally:
        sim.close()


def _ranks(spec: CreatureSpec, limbs) -> tuple[int, ...]:
    """Each limb's rank along its side from the front (0 foremost), by section then hip position."""
    by_name = {l.name: l for l in spec.limbs}
    key = {}
    for info in limbs:
        l = by_name.get(info.name)
        key[info.name] = (l.section, -float(np.asarray(l.rest_joints)[0, 2])) if l is not None else (0, 0.0)
    ranks = []
    for info in limbs:
        same = sorted((key[o.name], o.name) for o in limbs if o.side == info.side)
        ranks.append([n for _, n in same].index(info.name))
    return tuple(ranks)


def _row_order(m: dict[str, Any]) -> list[int]:
    """Diagram rows: left feet front to back, then right feet back to front (Hildebrand's LF LH RH RF for four)."""
    feet = m["feet"]
    left = sorted((f["rank"], i) for i, f in enumerate(feet) if f["side"] == "left")
    right = sorted(((-f["rank"], i) for i, f in enumerate(feet) if f["side"] == "right"))
    other = [i for i, f in enumerate(feet) if f["side"] not in ("left", "right")]
    return [i for _, i in left] + [i for _, i in right] + other


def footfall_diagram(record: GaitRecord, m: dict[str, Any], path: str, strides: float = 3.0) -> None:
    """Write Hildebrand's footfall diagram of ``record`` (measured as ``m``) as a PNG at ``path``.

    One row per foot, a bar for every tick it stands on the ground, over
    about ``strides`` strides from the reference foot's first touch-down;
    the title gives the speed, Froude number and duty factor. Raises
    :class:`ecs_loco.extras.MissingExtraError` without matplotlib.
    """
    require("plot", "the footfall diagram")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    planted = np.asarray(record.planted, dtype=bool)
    T = planted.shape[0]
    falls = footfalls(planted)
    start = int(falls[reference_foot(record)][0][0]) if len(falls[reference_foot(record)][0]) else 0
    span = int(round(strides * m["stride_s"] / record.dt)) if m["stride_s"] == m["stride_s"] else T
    stop = min(T, start + max(span, 2))
    rows = _row_order(m)
    fig, ax = plt.subplots(figsize=(8.0, 0.9 + 0.32 * len(rows)), dpi=90)
    for y, i in enumerate(rows):
        col = planted[start:stop, i]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], col.astype(np.int8), [0]])))
        bars = [(a * record.dt, (b - a) * record.dt) for a, b in zip(edges[::2], edges[1::2])]
        ax.broken_barh(bars, (y - 0.35, 0.7), facecolors="0.2" if record.sides[i] == "left" else "0.55")
    ax.set_yticks(range(len(rows)), [record.names[i] for i in rows])
    ax.invert_yaxis()
    ax.set_xlim(0.0, (stop - start) * record.dt)
    ax.set_xlabel("time (s); bars: foot on the ground")
    ax.set_title(f"{record.creature}, forward {record.speed.label}: {m['speed_mps']:.2f} m/s, Fr {m['froude']:.2f}, "
                 f"duty {m['duty']:.2f}, stride {m['stride_m']:.2f} m", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def report(creatures: list[str | CreatureSpec], speeds: list[Speed], out: str | None, seconds: float = 6.0,
           params: dict[str, Any] | None = None,
           log: Callable[[str], Any] | None = None) -> list[dict[str, Any]]:
    """Measure every creature at every speed; with ``out`` (a folder, made if missing) write a footfall diagram
    ``<creature>_<speed>.png`` each and ``gaits.json``. Returns the measurements."""
    results = []
    if out is not None:
        os.makedirs(out, exist_ok=True)
    for creature in creatures:
        for speed in speeds:
            record = record_gait(creature, speed, seconds=seconds, params=params)
            m = measure_gait(record)
            if out is not None:
                png = os.path.join(out, f"{record.creature}_{speed.label}.png")
                footfall_diagram(record, m, png)
                m["diagram"] = os.path.basename(png)
            results.append(m)
            if log is not None:
                log(_line(m))
    if out is not None:
        with open(os.path.join(out, "gaits.json"), "w") as f:
            json.dump({"results": results}, f, indent=1)
    return results


def _line(m: dict[str, Any]) -> str:
    phases = " ".join(f"{f['name']}:{f['phase']:.2f}" for f in m["feet"])
    return (f"{m['creature']:<12} {('sprint' if m['sprint'] else format(m['forward'], 'g')):>6} "
            f"v {m['speed_mps']:5.2f} m/s  Fr {m['froude']:5.2f}  duty {m['duty']:.2f}  stride {m['stride_m']:.2f} m "
            f"(λ/h {m['relative_stride']:.2f}, 2.3Fr^0.3 {m['alexander_stride']:.2f})  phases {phases}")


def main(argv: list[str] | None = None) -> int:
    """``python -m ecs_loco gait``: footfall diagrams and gait numbers measured from the poses."""
    parser = argparse.ArgumentParser(prog="python -m ecs_loco gait", description=plain(__doc__.split("\n\n")[0]))
    parser.add_argument("--creature", action="append", metavar="NAME",
                        help=f"a reference creature ({', '.join(REFERENCE_CREATURES)}) or a .gltf/.glb file; "
                             "repeat for more (default: every reference creature)")
    parser.add_argument("--scale", type=float, default=0.01, help="metres per unit of a glTF file (default 0.01)")
    parser.add_argument("--speeds", nargs="+", default=list(DEFAULT_SPEEDS), metavar="SPEED",
                        help="forward intents in (0, 1] and/or 'sprint' (default: 0.25 0.5 1 sprint)")
    parser.add_argument("--seconds", type=float, default=6.0, help="seconds recorded per walk (default 6)")
    parser.add_argument("--out", type=output_dir, metavar="DIR", help="write the diagrams and gaits.json here")
    parser.add_argument("--no-crawl", action="store_true", help="switch the quadruped crawl off (Body.crawl)")
    args = parser.parse_args(argv)
    try:
        speeds = [parse_speed(s) for s in args.speeds]
    except ValueError as e:
        parser.error(str(e))
    if args.out is not None:
        try:
            require("plot", "the footfall diagram")
        except MissingExtraError as e:
            parser.error(str(e))
    creatures: list[str | CreatureSpec] = []
    for name in args.creature or list(REFERENCE_CREATURES):
        if name in REFERENCE_CREATURES:
            creatures.append(name)
        elif name.lower().endswith((".gltf", ".glb")):
            try:
                creatures.append(load_gltf(name, scale=args.scale))
            except ValueError as e:
                parser.error(str(e))
        else:
            parser.error(f"--creature must be a reference creature ({', '.join(REFERENCE_CREATURES)}) "
                         f"or a .gltf/.glb file, got {name!r}")
    report(creatures, speeds, args.out, seconds=args.seconds, params={"crawl": False} if args.no_crawl else None,
           log=lambda s: print(s, flush=True))
    if args.out:
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

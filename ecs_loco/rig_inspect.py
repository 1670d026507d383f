"""``python -m ecs_loco inspect MODEL``: what automatic set-up makes of a rigged glTF file, and why.

Prints the body bone, the facing and the evidence for it, every leg with its
side and bones, the chains set-up looked at and why each is or is not a leg,
the control bones it left out, the ride height and parameters, and the clips;
``--out PNG`` also draws the rig (body frame, seen from above and from the
side) with each leg in its own colour (needs the ``plot`` extra, matplotlib).
A file set-up cannot decide on prints the refusal, which lists the chains it
saw and the ``limbs=``/``body=`` override that would decide it, and exits 1.
``--walk SECONDS`` also walks the creature straight ahead at full intent on
flat ground and on hills and prints how it went (:func:`walk_figures`).
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.cli import output_file, plain
from ecs_loco.core.terrain import Terrain
from ecs_loco.extras import require
from ecs_loco.gltf import load_gltf
from ecs_loco.simulation import Simulation

if TYPE_CHECKING:
    from ecs_loco.creatures import CreatureSpec

__all__ = ["WALK_GROUNDS", "main", "plot_rig", "walk_figures", "walk_report"]

#: The grounds :func:`walk_report` walks a creature on, by name: a 60 m square of flat ground, and of hills
#: 0.2 m high with a 6 m wavelength (seed 3), the ones the tests and docs/rigs.md measure on.
WALK_GROUNDS = {
    "flat": lambda: Terrain.flat(60.0),
    "hills": lambda: Terrain.hills(60.0, amplitude=0.2, wavelength=6.0, seed=3),
}


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return v


def main(argv: list[str] | None = None) -> int:
    """Run the sub-command on ``argv`` (without ``inspect``); 0 when set-up succeeds, 1 when it refuses."""
    parser = argparse.ArgumentParser(prog="python -m ecs_loco inspect", description=plain(__doc__),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model", help="a rigged .glb or .gltf file")
    parser.add_argument("--scale", type=_positive, default=1.0, help="file units to metres (0.01 for centimetres)")
    parser.add_argument("--forward", help="the rig's front in file axes (+z, -x, ...), overriding set-up's choice")
    parser.add_argument("--body", help="the body bone, overriding set-up's choice")
    parser.add_argument("--limbs", help="comma-separated first bones of the legs, overriding set-up's choice")
    parser.add_argument("--out", metavar="PNG", type=output_file, help="also draw the rig with its legs coloured")
    parser.add_argument("--walk", metavar="SECONDS", type=_positive,
                        help="also walk it straight ahead this long on flat ground and on hills, and say how it went")
    args = parser.parse_args(argv)
    limbs = [s.strip() for s in args.limbs.split(",") if s.strip()] if args.limbs else None
    try:
        spec = load_gltf(args.model, scale=args.scale, body=args.body, limbs=limbs, forward=args.forward)
    except (ValueError, TypeError) as e:
        print(f"set-up refused: {e}", file=sys.stderr)
        return 1
    print(spec.rig.setup.text())
    if args.out:
        plot_rig(spec, args.out)
        print(f"wrote {args.out}")
    if args.walk:
        print(walk_report(spec, args.walk))
    return 0


def walk_figures(spec: CreatureSpec, ground: Terrain, seconds: float = 8.0) -> dict[str, float]:
    """Walk ``spec`` straight ahead at full intent on ``ground`` from its centre for ``seconds``; how it went.

    Returns :meth:`Simulation.metrics <ecs_loco.Simulation.metrics>` plus
    ``distance_share``: the ground distance the body covered along its path,
    sampled once a second (so a step's sway is not counted, a turn of the
    path is), over the distance asked (``commanded_m``), and ``speed_m_s``,
    that distance over the time. The start, easing up to speed, is counted.
    Raises ValueError for ``seconds`` not a whole number >= 1 of seconds.
    """
    if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or seconds < 1 or seconds != int(seconds):
        raise ValueError(f"seconds must be a whole number >= 1, got {seconds!r}")
    sim = Simulation(ground)
    c = sim.spawn(spec)
    sim.drive(c, forward=1.0)
    prev, walked = sim.pose(c).body_position[[0, 2]].copy(), 0.0
    for _ in range(int(seconds)):
        sim.run(1.0)
        now = sim.pose(c).body_position[[0, 2]].copy()
        walked += float(np.linalg.norm(now - prev))
        prev = now
    m = dict(sim.metrics(c))
    m["distance_share"] = walked / m["commanded_m"] if m["commanded_m"] > 0 else 0.0
    m["speed_m_s"] = walked / float(seconds)
    return m


def walk_report(spec: CreatureSpec, seconds: float = 8.0, figures: dict[str, dict[str, float]] | None = None) -> str:
    """Lines saying how ``spec`` walks on each of :data:`WALK_GROUNDS` (see :func:`walk_figures`).

    ``figures``: what :func:`walk_figures` measured on each ground, by name, if already measured.
    """
    if figures is None:
        figures = {name: walk_figures(spec, ground(), int(seconds)) for name, ground in WALK_GROUNDS.items()}
    asked = next(iter(figures.values()))["commanded_m"] / int(seconds)
    lines = [f"walk: {int(seconds)} s straight ahead at full intent ({asked:.3g} m/s asked)"]
    for name, m in figures.items():
        lines.append(
            f"  {name}: {100 * m['distance_share']:.0f}% of the distance asked ({m['speed_m_s']:.2f} m/s), "
            f"foot skate {1000 * m['foot_skate_max_m']:.1f} mm, statically stable {100 * m['stable_fraction']:.0f}% "
            f"of ticks, legs touching {int(m['limb_contact_ticks'])} ticks")
    return "\n".join(lines)


def plot_rig(spec: CreatureSpec, path: str | pathlib.Path) -> pathlib.Path:
    """Draw an imported ``spec``'s rig to ``path`` (PNG): top and side views, body frame, legs coloured.

    Joints and bones of the body are grey (control bones left out), each leg has its own colour and its
    rest pose as set-up settled it (dashed where it differs from the bind
    pose), the ground is the line ``ride_height`` below the body origin.
    Raises ValueError for a spec without a rig; needs the ``plot`` extra.
    """
    require("plot", "drawing a rig")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rig = spec.rig
    if rig is None:
        raise ValueError(f"spec {spec.name!r} has no rig to draw (not an imported model)")
    pos = rig.bind[:, :3, 3]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    # tab10 without its grey, which the body's bones use.
    palette = [plt.get_cmap("tab10")(k) for k in (0, 1, 2, 3, 4, 5, 6, 8, 9)]
    leg_joint = {q for m in rig.limb_joints.values() for q in m if q >= 0}
    helpers = set(rig.setup.helper_bones) if rig.setup is not None else set()
    shown = [j for j, name in enumerate(rig.names) if name not in helpers]
    for ax, (a, b, xl, yl) in zip(axes, [(0, 2, "x (left) m", "z (forward) m"), (2, 1, "z (forward) m", "y (up) m")]):
        for m in rig.meshes:
            ax.scatter(m.positions[:, a], m.positions[:, b], s=1, c="0.85", zorder=0)
        for j in shown:
            p = rig.parents[j]
            if p >= 0 and j not in leg_joint and rig.names[p] not in helpers:
                ax.plot(pos[[p, j], a], pos[[p, j], b], c="0.45", lw=1.5, zorder=1)
        ax.scatter(pos[shown, a], pos[shown, b], s=6, c="0.3", zorder=2)
        for k, limb in enumerate(spec.limbs):
            c = palette[k % len(palette)]
            bind = rig.limb_bind.get(limb.name)
            rest = limb.rest_joints
            if bind is not None and not np.allclose(bind, rest):
                ax.plot(bind[:, a], bind[:, b], c=c, lw=1, ls="--", zorder=3)
            ax.plot(rest[:, a], rest[:, b], c=c, lw=2.5, marker="o", ms=3, zorder=4,
                    label=f"{limb.name} ({limb.side})" if a == 0 else None)
        if b == 1:
            ax.axhline(-spec.ride_height, c="tab:brown", lw=1)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].invert_xaxis()  # seen from above with the front up, the creature's left is on the page's left
    axes[0].set_title("from above (front up)")
    axes[1].set_title("from the left side (front right)")
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.suptitle(f"{pathlib.Path(rig.source).name}: {len(spec.limbs)} legs, ride height {spec.ride_height:.3f} m")
    fig.tight_layout()
    out = pathlib.Path(path)
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out

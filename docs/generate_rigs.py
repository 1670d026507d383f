"""Regenerate docs/rigs.md and its pictures: ``python -m ecs_loco inspect`` on every test rig.

Usage (from the repository root, with the package installed editable and the ``plot`` extra)::

    python docs/generate_rigs.py            # write docs/rigs.md and docs/rigs/*.png
    python docs/generate_rigs.py --check    # fail if docs/rigs.md differs from what it would write

The rigs are the ones the tests build in code (``tests/artist_rigs.py`` and ``tests/rigs.py``), written
as real glTF files into a temporary folder; the page shows what set-up printed for each and the picture
``inspect --out`` drew. Nothing in docs/rigs.md is typed by hand: edit this script or the code.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile

DOCS = pathlib.Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))

from ecs_loco.gltf import load_gltf  # noqa: E402
from ecs_loco.gltf.tuning import SetupTuning  # noqa: E402
from ecs_loco.rig_inspect import plot_rig  # noqa: E402
from tests import artist_rigs as art  # noqa: E402
from tests import rigs  # noqa: E402

INTRO = """# Rigs set-up has been tried on

`load_gltf` finds a creature's legs, body and front on its own (see [Creatures and glTF](creatures.md)).
Below is what it makes of each rig the tests build in code, one per convention that files exported from
Blender and other tools follow: bones along their local +Y whose last tail is the foot, IK targets and poles
parented to the armature root, a body chain with a head and pincers, legs of five and six bones, legs spread
flat or raised in the bind pose, fronts along -X or +X, side names that contradict the geometry, two skins in
centimetres, Mixamo names; and the rigs of the older tests. Each block is the output of

```
python -m ecs_loco inspect MODEL [--scale S] --out PICTURE.png
```

on that rig. In the pictures every leg has its own colour; a dashed line is the bind pose of a leg that set-up
re-posed to stand, the brown line the ground at the ride height. Regenerate the page with
`python docs/generate_rigs.py`.
"""


def _rigs(folder: pathlib.Path) -> list[tuple[str, str, pathlib.Path, float]]:
    """``(title, what it shows, file, scale)`` of every rig on the page."""
    out = []
    bones, walk = art.blender_spider()
    out.append(("Blender spider", "eight five-bone legs named `.L`/`.R`, IK targets and poles under the root, "
                "head with pincers and an abdomen, a walk clip", art.write_armature(folder / "blender_spider.glb", bones, walk=walk), 1.0))
    out.append(("Hexapod facing -X", "six six-bone legs named `front_leg_01_l` ... straight under a bare root, no clip",
                art.write_armature(folder / "hexapod_minus_x.glb", art.hexapod_spider(), facing="-x"), 1.0))
    bones, walk = art.blender_spider("spread")
    out.append(("Spread bind pose", "the Blender spider modelled with its legs spread flat",
                art.write_armature(folder / "spread_spider.glb", bones, walk=walk), 1.0))
    bones, _ = art.blender_spider("raised")
    out.append(("Raised bind pose", "the Blender spider modelled with its legs raised",
                art.write_armature(folder / "raised_spider.glb", bones), 1.0))
    bones, walk = art.blender_spider(swap_names=True)
    out.append(("Contradicting side names, facing +X", "every `.L` leg lies on the rig's right",
                art.write_armature(folder / "swapped_names_plus_x.glb", bones, walk=walk, facing="+x"), 1.0))
    bones, walk = art.blender_spider()
    legs = [b.name for b in bones if b.name.startswith("leg")]
    skins = [[b.name for b in bones if b.name not in legs], ["Thorax", *legs]]
    out.append(("Two skins in centimetres", "the Blender spider in centimetres, body and legs in separate skins",
                art.write_armature(folder / "two_skins_cm.glb", bones, skins=skins, scale=100.0, walk=walk), 0.01))
    out.append(("Mixamo-named quadruped", "`mixamorig:LeftArm` ... `mixamorig:RightUpLeg`, a neck, head and tail",
                art.write_armature(folder / "mixamo_quadruped.glb", art.quadruped_mixamo()), 1.0))
    out.append(("Joint-only spider", "the older tests' spider: joints placed without bone rotations",
                rigs.write_rig(folder / "joint_spider.glb", rigs.spider()), 1.0))
    unweighted = ["Root"] + [f"IK_{w}{s}" for w in ("Front", "Hind") for s in "LR"]
    out.append(("Quadruped with toes and IK controls, in centimetres", "four-bone legs, three toes per paw",
                rigs.write_rig(folder / "toes_cm.glb", rigs.quadruped(bones=4, toes=3, controls=True, size=100.0),
                               unweighted=unweighted), 0.01))
    return out


def _tuning_table() -> str:
    rows = ["## The numbers set-up works with", "",
            "`ecs_loco.gltf.tuning.SetupTuning` (pass another to `ecs_loco.gltf.autosetup.build_spec(..., tuning=)`):", "",
            "| field | default | what it does |", "|---|---|---|"]
    rows += [f"| `{name}` | {default:g} | {doc} |" for name, default, doc in SetupTuning.describe()]
    return "\n".join(rows) + "\n"


def render(pictures: pathlib.Path | None) -> str:
    """The page; with ``pictures`` a folder, also draw each rig there."""
    parts = [INTRO, _tuning_table()]
    with tempfile.TemporaryDirectory() as tmp:
        for title, what, path, scale in _rigs(pathlib.Path(tmp)):
            spec = load_gltf(path, scale=scale)
            png = f"rigs/{path.stem}.png"
            if pictures is not None:
                plot_rig(spec, pictures / f"{path.stem}.png")
            text = spec.rig.setup.text().replace(str(path), path.name)
            flag = f" --scale {scale:g}" if scale != 1.0 else ""
            parts.append(f"## {title}\n\n{what}.\n\n```\n$ python -m ecs_loco inspect {path.name}{flag} --out {png}\n"
                         f"{text}\n```\n\n![{title}]({png})\n")
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="regenerate docs/rigs.md and docs/rigs/*.png")
    parser.add_argument("--check", action="store_true", help="fail if docs/rigs.md is not what this writes")
    args = parser.parse_args(argv)
    page = DOCS / "rigs.md"
    if args.check:
        if page.read_text() != render(None):
            print("docs/rigs.md is stale: run python docs/generate_rigs.py", file=sys.stderr)
            return 1
        return 0
    (DOCS / "rigs").mkdir(exist_ok=True)
    page.write_text(render(DOCS / "rigs"))
    print(f"wrote {page.relative_to(ROOT)} and docs/rigs/*.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

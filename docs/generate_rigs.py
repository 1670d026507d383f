"""Regenerate docs/rigs.md and its pictures: ``python -m ecs_loco inspect`` on every test rig.

Usage (from the repository root, with the package installed editable and the ``plot`` extra)::

    python docs/generate_rigs.py            # write docs/rigs.md and docs/rigs/*.png
    python docs/generate_rigs.py --check    # fail if docs/rigs.md differs from what it would write

The rigs are the ones the tests build in code (``tests/artist_rigs.py`` and ``tests/rigs.py``), written
as real glTF files into a temporary folder; the page shows what set-up printed for each, how it walked
(``inspect --walk``) and the picture ``inspect --out`` drew. The Khronos sample Fox is not part of the
repository: where ``../shared/models/fox/Fox.glb`` is found (beside the repository or a worktree's
folder) its section and table row are measured, elsewhere they are kept as the page has them, so
``--check`` passes with or without it. Nothing in docs/rigs.md is typed by hand: edit this script or the code.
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
from ecs_loco.rig_inspect import WALK_GROUNDS, plot_rig, walk_figures, walk_report  # noqa: E402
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
python -m ecs_loco inspect MODEL [--scale S] --out PICTURE.png --walk 8
```

on that rig. In the pictures every leg has its own colour; a dashed line is the bind pose of a leg that set-up
re-posed to stand, the brown line the ground at the ride height. `--walk 8` walks the creature straight ahead at
full intent for 8 s on flat ground and on hills 0.2 m high (6 m wavelength) and says how it went: the distance it
covered along its path (sampled once a second) as a share of the distance asked, the start counted; the largest
slide of a planted foot (skate); the share of ticks its centre of mass stood inside the polygon of its planted feet
(statically stable: a trot or a fast wave gait is not, by design); ticks in which two of its legs touched.
Regenerate the page with `python docs/generate_rigs.py`.
"""

WALK_S = 8
FOX = "fox/Fox.glb"
FOX_TITLE = "The Fox (Khronos sample)"
FOX_BEGIN = "<!-- the Fox: measured where its model is found beside the repository, kept as it is where it is not -->"
FOX_END = "<!-- end of the Fox -->"
FOX_ROW = f"| [{FOX_TITLE}]"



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


def _fox_model() -> pathlib.Path | None:
    """The shared Fox beside the repository (or a worktree's folder), or None."""
    for base in ROOT.parents:
        if (base / "shared" / "models" / FOX).is_file():
            return base / "shared" / "models" / FOX
    return None


def _anchor(title: str) -> str:
    return "".join(c for c in title.lower().replace(" ", "-") if c.isalnum() or c in "-_")


def _row(title: str, spec, figures: dict[str, dict[str, float]]) -> str:
    f, h = figures["flat"], figures["hills"]
    skate = 1000 * max(f["foot_skate_max_m"], h["foot_skate_max_m"])
    return (f"| [{title}](#{_anchor(title)}) | {len(spec.limbs)} | {100 * f['distance_share']:.0f}% | "
            f"{100 * h['distance_share']:.0f}% | {skate:.1f} | {100 * f['stable_fraction']:.0f}% / "
            f"{100 * h['stable_fraction']:.0f}% | {int(f['limb_contact_ticks'])} / {int(h['limb_contact_ticks'])} |")


def _walks(spec) -> dict[str, dict[str, float]]:
    return {name: walk_figures(spec, ground(), WALK_S) for name, ground in WALK_GROUNDS.items()}


def _block(title: str, what: str, command: str, text: str, picture: str | None) -> str:
    shown = f"\n\n![{title}]({picture})" if picture else ""
    return f"## {title}\n\n{what}.\n\n```\n$ {command}\n{text}\n```{shown}\n"


def _fox(old: str | None) -> tuple[str, str]:
    """The Fox's table row and section: measured if the model is here, else as the ``old`` page has them."""
    path = _fox_model()
    if path is None:
        row = next((line for line in (old or "").splitlines() if line.startswith(FOX_ROW)), None)
        if old is not None and FOX_BEGIN in old and FOX_END in old and row is not None:
            return row, old[old.index(FOX_BEGIN):old.index(FOX_END) + len(FOX_END)] + "\n"
        return (f"{FOX_ROW}(#{_anchor(FOX_TITLE)}) | not measured: the model was not found | | | | | |",
                f"{FOX_BEGIN}\n## {FOX_TITLE}\n\nNot measured: the model was not found.\n{FOX_END}\n")
    spec = load_gltf(path, scale=0.01)
    figures = _walks(spec)
    text = spec.rig.setup.text().replace(str(path), path.name) + "\n" + walk_report(spec, WALK_S, figures)
    block = _block(FOX_TITLE, "the Khronos glTF sample model (not part of this repository), in centimetres; "
                   "no picture, as its mesh is not ours to publish",
                   f"python -m ecs_loco inspect Fox.glb --scale 0.01 --walk {WALK_S}", text, None)
    return _row(FOX_TITLE, spec, figures), f"{FOX_BEGIN}\n{block}{FOX_END}\n"


def _tuning_table() -> str:
    rows = ["## The numbers set-up works with", "",
            "`ecs_loco.gltf.tuning.SetupTuning` (pass another to `ecs_loco.gltf.autosetup.build_spec(..., tuning=)`):", "",
            "| field | default | what it does |", "|---|---|---|"]
    rows += [f"| `{name}` | {default:g} | {doc} |" for name, default, doc in SetupTuning.describe()]
    return "\n".join(rows) + "\n"


def render(pictures: pathlib.Path | None, old: str | None = None) -> str:
    """The page; with ``pictures`` a folder, also draw each rig there. ``old``: the page as it is (for the Fox)."""
    rows = ["## How each rig walks", "",
            f"From `inspect --walk {WALK_S}` (below, per rig): legs set-up found, the share of the distance asked "
            "it covered on flat ground and on hills, the largest foot skate on either (mm), the share of ticks "
            "statically stable and the ticks its legs touched (flat / hills).", "",
            "| rig | legs | flat | hills | skate (mm) | statically stable | legs touching |",
            "|---|---|---|---|---|---|---|"]
    blocks = []
    with tempfile.TemporaryDirectory() as tmp:
        for title, what, path, scale in _rigs(pathlib.Path(tmp)):
            spec = load_gltf(path, scale=scale)
            png = f"rigs/{path.stem}.png"
            if pictures is not None:
                plot_rig(spec, pictures / f"{path.stem}.png")
            figures = _walks(spec)
            rows.append(_row(title, spec, figures))
            text = spec.rig.setup.text().replace(str(path), path.name) + "\n" + walk_report(spec, WALK_S, figures)
            flag = f" --scale {scale:g}" if scale != 1.0 else ""
            blocks.append(_block(title, what, f"python -m ecs_loco inspect {path.name}{flag} --out {png} --walk {WALK_S}",
                                 text, png))
    fox_row, fox_block = _fox(old)
    rows.append(fox_row)
    return "\n".join([INTRO, "\n".join(rows) + "\n", _tuning_table(), *blocks, fox_block])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="regenerate docs/rigs.md and docs/rigs/*.png")
    parser.add_argument("--check", action="store_true", help="fail if docs/rigs.md is not what this writes")
    args = parser.parse_args(argv)
    page = DOCS / "rigs.md"
    if args.check:
        old = page.read_text() if page.is_file() else None
        if old != render(None, old):
            print("docs/rigs.md is stale: run python docs/generate_rigs.py", file=sys.stderr)
            return 1
        return 0
    (DOCS / "rigs").mkdir(exist_ok=True)
    page.write_text(render(DOCS / "rigs", page.read_text() if page.is_file() else None))
    print(f"wrote {page.relative_to(ROOT)} and docs/rigs/*.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``python -m demo_game``: the playable demo, its headless modes and the benchmark.

Everything that can be refused is refused before the GL set-up: the
arguments (a creature that does not exist, an output path whose folder is
missing or not writable), a missing ``demo`` (or, for ``--bench``, ``plot``)
extra, and a missing display. With no display and no ``--headless`` the
program prints one line and exits with status 2.

``PYGLET_HEADLESS=1`` in the environment (pyglet's own switch) means the same
as ``--headless``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from ecs_loco.cli import output_dir, output_file
from ecs_loco.creatures import REFERENCE_CREATURES
from ecs_loco.extras import missing_message

NO_DISPLAY = "demo_game: no display found; run with --headless (e.g. --headless --frames 120 --screenshot shot.png)"

#: The values of ``PYGLET_HEADLESS`` that pyglet itself reads as true.
PYGLET_TRUE = ("true", "TRUE", "True", "1")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m demo_game", description="ecs-loco demo game",
                                epilog="PYGLET_HEADLESS=1 in the environment means the same as --headless.")
    p.add_argument("--headless", action="store_true", help="render offscreen (no window)")
    p.add_argument("--frames", type=int, default=None, help="render this many frames, then exit")
    p.add_argument("--screenshot", metavar="PATH", type=output_file, help="save the last frame as a PNG")
    p.add_argument("--crowd", type=int, default=0, metavar="N", help="N procedural spiders across the level")
    p.add_argument("--stats", metavar="PATH", type=output_file, help="write frame timing statistics as JSON")
    p.add_argument("--creature", default="spider", choices=list(REFERENCE_CREATURES),
                   help="the first creature (default: spider)")
    p.add_argument("--no-twins", action="store_true", help="start without keyframe twins")
    p.add_argument("--thesis", action="store_true",
                   help="start with the feature switches (F1-F6) off: the thesis's behaviour, corrected")
    p.add_argument("--no-dust", action="store_true", help="start with the footstep dust puffs off (G toggles)")
    p.add_argument("--width", type=int, default=1280)
    p.add_argument("--height", type=int, default=720)
    p.add_argument("--bench", action="store_true", help="the thesis's four-run comparison (headless)")
    p.add_argument("--seconds", type=float, default=30.0, help="seconds per --bench run (default 30)")
    p.add_argument("--out", default="bench_out", metavar="DIR", type=output_dir, help="--bench output directory")
    p.add_argument("--model", metavar="PATH", help="a rigged glTF creature (.glb/.gltf) shown with M")
    p.add_argument("--scale", type=float, default=1.0, help="--model units to metres (0.01 for centimetres)")
    p.add_argument("--level", metavar="PATH",
                   help="a glTF level (.glb/.gltf, +Y up, metres) as the ground instead of the built-in one")
    p.add_argument("--save-level", metavar="PATH", type=output_file,
                   help="write the built-in level (heightfield, obstacles, mesh features) as a .glb for --level, "
                        "then exit")
    a = p.parse_args(argv)
    if a.frames is not None and a.frames < 1:
        p.error(f"--frames must be >= 1, got {a.frames}")
    if a.crowd < 0:
        p.error(f"--crowd must be >= 0, got {a.crowd}")
    if a.seconds <= 0:
        p.error(f"--seconds must be > 0, got {a.seconds}")
    if a.width < 64 or a.height < 64:
        p.error(f"--width/--height must be >= 64, got {a.width}x{a.height}")
    return a


def has_display() -> bool:
    """Whether a window can be opened: on Linux and other X/Wayland systems, DISPLAY or WAYLAND_DISPLAY."""
    if sys.platform.startswith(("win", "darwin")):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def env_headless() -> bool:
    """Whether the user asked pyglet for headless rendering through its own ``PYGLET_HEADLESS`` variable."""
    return os.environ.get("PYGLET_HEADLESS", "") in PYGLET_TRUE


def main(argv=None) -> int:
    a = parse_args(argv)
    if a.save_level:
        from demo_game.level import build_level
        from demo_game.level_file import save_level

        try:
            n = save_level(build_level(), a.save_level)
        except ImportError as e:  # the mesh features need numba (the fast extra)
            print(f"demo_game: --save-level: {e}", file=sys.stderr)
            return 2
        print(f"demo_game: wrote the built-in level ({n} meshes) to {a.save_level}")
        return 0
    for extra, purpose in (("demo", "python -m demo_game"), *((("plot", "--bench"),) if a.bench else ())):
        message = missing_message(extra, purpose)
        if message is not None:
            print(f"demo_game: {message}", file=sys.stderr)
            return 2
    headless = a.headless or a.bench or env_headless()
    if not headless and not has_display():
        print(NO_DISPLAY, file=sys.stderr)
        return 2
    from ecs_loco.bench.compile_cost import FILL_COMMAND
    from ecs_loco.core import jit

    if jit.compile_in_background(FILL_COMMAND):
        print("demo_game: compiling the tick's kernels in the background (numba, once, then cached); "
              "the ticks run on numpy, slower, until it ends", file=sys.stderr)
    import pyglet

    pyglet.options["headless"] = headless
    pyglet.options["debug_gl"] = False
    try:
        import pyglet.window
    except Exception as e:  # NoSuchDisplayException and friends
        if type(e).__name__ == "NoSuchDisplayException":
            print(NO_DISPLAY, file=sys.stderr)
            return 2
        raise
    if a.bench:
        from demo_game.bench import run_bench

        run_bench(a.seconds, a.out, width=a.width, height=a.height)
        return 0
    from demo_game import features as ft
    from demo_game.app import App

    level = None
    if not a.level:
        from demo_game.level import build_level

        try:
            level = build_level()
        except ImportError as e:  # the mesh features need numba (the fast extra)
            print(f"demo_game: the level without its mesh features: {e}", file=sys.stderr)
            level = build_level(features=None)
    else:
        from demo_game.level import gltf_level

        try:
            level = gltf_level(a.level)
        except ValueError as e:
            print(f"demo_game: --level: {e}", file=sys.stderr)
            return 2
    model = None
    if a.model:
        from ecs_loco import load_gltf

        try:
            model = load_gltf(a.model, scale=a.scale)
        except ValueError as e:
            print(f"demo_game: --model: {e}", file=sys.stderr)
            return 2
    app = App(a.width, a.height, creature=a.creature, crowd=a.crowd, twins=not a.no_twins and a.crowd == 0,
              gallery=a.crowd == 0 and not a.level, visible=not headless, model=model, level=level,
              features=ft.thesis_state() if a.thesis else None)
    if a.no_dust:
        app.world.set_dust(False)
    try:
        if headless or a.frames is not None:
            app.run_frames(a.frames or 120, screenshot=a.screenshot)
        else:
            app.run()
        if a.stats:
            with open(a.stats, "w") as f:
                json.dump(app.stats(), f, indent=2)
            print(json.dumps(app.stats()))
    finally:
        app.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())

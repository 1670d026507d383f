"""``python -m ecs_loco``: the headless walk.

``python -m ecs_loco course`` runs the obstacle course instead (see
:mod:`ecs_loco.course`), ``python -m ecs_loco bench`` the benchmarks
(:data:`SUBCOMMANDS` lists them; ``--help`` shows them).

Runs every reference creature through the standard scenarios (flat, hills,
slope, turn, sprint, strafe, wall, cliff) and prints a table of the realism
metrics per creature and scenario. ``--json PATH`` also writes them.
``--thesis`` (both commands) switches off every behaviour that goes beyond the
thesis (:data:`ecs_loco.creatures.THESIS_RULES`: the feature switches, and the body
tilting only while every foot is planted): the before-and-after comparison.
"""

from __future__ import annotations

import argparse
import inspect
import json
import re
import sys
import time

from ecs_loco.bench import main as bench_main
from ecs_loco.cli import output_file, plain
from ecs_loco.course import ALL_SECTIONS, GROUNDS, run_section
from ecs_loco.creatures import REFERENCE_CREATURES, THESIS_RULES
from ecs_loco.gait_report import main as gait_main
from ecs_loco.rig_inspect import main as inspect_main
from ecs_loco.scenarios import SCENARIOS, run_scenario

#: The sub-commands, as ``--help`` lists them (``walk`` is also what runs with none given).
SUBCOMMANDS = {
    "walk": "(the default) every reference creature through the standard scenarios, a table of realism metrics",
    "course": "every reference creature autopiloted through the obstacle course, a table per section",
    "bench": "how long a tick takes for crowds of spiders on hills (python -m ecs_loco bench --help)",
    "inspect": "what automatic set-up finds in a rigged glTF file, and why (python -m ecs_loco inspect --help)",
    "gait": "footfall diagrams and gait numbers (duty, phase, stride, Froude) measured from the poses",
}

#: Table columns of the realism metrics (key, title, format), shared by the walk and the course tables.
METRIC_COLUMNS = {
    "progress_m": ("progress m", "{:>10.2f}"),
    "commanded_m": ("asked m", "{:>8.2f}"),
    "foot_skate_max_m": ("skate m", "{:>8.4f}"),
    "penetration_max_m": ("pen m", "{:>7.3f}"),
    "float_max_m": ("float m", "{:>8.3f}"),
    "stability_margin_min_m": ("margin min", "{:>10.3f}"),
    "stable_fraction": ("stable", "{:>7.2f}"),
    "neighbour_violations": ("nb viol", "{:>7d}"),
    "reach_error_max_m": ("reach err", "{:>9.4f}"),
    "tilt_error_median_deg": ("tilt° med", "{:>9.2f}"),
    "limb_contact_ticks": ("contacts", "{:>8d}"),
    "limb_contact_depth_max_m": ("contact m", "{:>9.3f}"),
}


def _metric_columns(*keys: str) -> list[tuple[str, str, str]]:
    return [(k, *METRIC_COLUMNS[k]) for k in keys]


COLUMNS = [
    ("creature", "creature", "{:<12}"),
    ("scenario", "scenario", "{:<8}"),
    *_metric_columns(*METRIC_COLUMNS),
]


def _subcommand_list() -> str:
    width = max(map(len, SUBCOMMANDS))
    return "sub-commands:\n" + "\n".join(f"  {name:<{width}}  {text}" for name, text in SUBCOMMANDS.items())


def _parse(prog: str, description: str, which: str, names, argv, usage: str | None = None,
           epilog: str | None = None, more=None) -> argparse.Namespace:
    """The options the walk and the course share, plus ``which`` (``--scenario`` / ``--section``) from ``names``;
    ``more(parser)`` adds a command's own."""
    parser = argparse.ArgumentParser(prog=prog, usage=usage, description=plain(description), epilog=epilog,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--creature", choices=list(REFERENCE_CREATURES), action="append", help="only these creatures")
    parser.add_argument(which, choices=list(names), action="append", help=f"only these {which[2:]}s")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", metavar="PATH", type=output_file, help="also write the results as JSON")
    parser.add_argument("--no-crawl", action="store_true",
                        help="switch the quadruped crawl off (Body.crawl): the four-legged gait from before it")
    parser.add_argument("--thesis", action="store_true",
                        help="switch off the behaviours beyond the thesis (stable lift-off, speed gait, adaptive steps, "
                             "multi-joint IK, joint limits, crawl, riding the feet mid-step)")
    if more is not None:
        more(parser)
    return parser.parse_args(argv)


def _header(columns) -> str:
    """Column titles padded and aligned like the values their formats print."""
    out = []
    for _, title, fmt in columns:
        width = re.match(r"[<>]?(\d+)", fmt.split(":")[1]).group(1)
        out.append(f"{title:<{width}}" if "<" in fmt else f"{title:>{width}}")
    return " ".join(out)


def walk(argv: list[str] | None = None) -> int:
    args = _parse("python -m ecs_loco", __doc__.split("\n\n")[0], "--scenario", SCENARIOS, argv,
                  usage="python -m ecs_loco [walk | course | bench] [options]", epilog=_subcommand_list())
    params = {**(THESIS_RULES if args.thesis else {}), **({"crawl": False} if args.no_crawl else {})} or None
    creatures = args.creature or list(REFERENCE_CREATURES)
    scenarios = args.scenario or list(SCENARIOS)
    print(_header(COLUMNS), flush=True)
    rows = []
    t0 = time.perf_counter()
    for name in creatures:
        for sc in scenarios:
            sim, body = run_scenario(name, sc, seed=args.seed, params=params)
            m = sim.metrics(body)
            sim.close()
            row = {"creature": name, "scenario": sc, **m}
            rows.append(row)
            print(" ".join(fmt.format(row[key]) for key, _, fmt in COLUMNS), flush=True)
    print(f"{len(rows)} runs in {time.perf_counter() - t0:.1f} s wall time (fixed tick 1/60 s)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"results": rows}, f, indent=1)
        print(f"wrote {args.json}")
    return 0


COURSE_COLUMNS = [
    ("creature", "creature", "{:<12}"),
    ("section", "section", "{:<9}"),
    ("finished", "done", "{!s:<5}"),
    ("seconds", "time s", "{:>7.1f}"),
    ("progress_m", "walked m", "{:>8.2f}"),
    *_metric_columns("foot_skate_max_m", "penetration_max_m", "float_max_m", "stability_margin_min_m", "stable_fraction",
                     "neighbour_violations", "reach_error_max_m", "tilt_error_median_deg", "limb_contact_ticks",
                     "limb_contact_depth_max_m"),
    ("outcome", "outcome (expected)", "{:<18}"),
]


def _course_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ground", choices=list(GROUNDS), default="terrain",
                        help="run the heightfield sections on the heightfield (terrain) or on its triangle copy "
                             "(mesh); the mesh sections are on meshes either way")


def _course_cell(row: dict, key: str, fmt: str) -> str:
    if key == "outcome":
        return f"{row['outcome']} ({row['expected']})" if "outcome" in row else ""
    return fmt.format(row[key])


def course(argv: list[str] | None = None) -> int:
    """``python -m ecs_loco course``: every reference creature autopiloted through the obstacle course.

    Every section runs unless ``--section`` names some: the heightfield ones, then the ones on meshes (a
    bridge, a moving platform, a tunnel, a wall, a ceiling). The exit status is 1 unless every section
    ended as expected: finished, or at the wall and the ceiling the outcome expected of a creature that
    does or does not climb.
    """
    args = _parse("python -m ecs_loco course", inspect.cleandoc(course.__doc__), "--section", ALL_SECTIONS, argv,
                  more=_course_options)
    params = {**(THESIS_RULES if args.thesis else {}), **({"crawl": False} if args.no_crawl else {})} or None
    creatures = args.creature or list(REFERENCE_CREATURES)
    sections = args.section or list(ALL_SECTIONS)
    print(_header(COURSE_COLUMNS), flush=True)
    rows = []
    total = len(creatures) * len(sections)
    t0 = time.perf_counter()
    for name in creatures:
        for sec in sections:
            print(f"\r[{len(rows) + 1:>3}/{total}] {name} {sec} ... {time.perf_counter() - t0:5.1f} s",
                  end="", file=sys.stderr, flush=True)
            row = run_section(name, sec, seed=args.seed, params=params, ground=args.ground)
            rows.append(row)
            print("\r\033[K", end="", file=sys.stderr, flush=True)
            print(" ".join(_course_cell(row, key, fmt) for key, _, fmt in COURSE_COLUMNS).rstrip(), flush=True)
    finished = sum(r["finished"] for r in rows)
    expected = sum(r["as_expected"] for r in rows)
    print(f"{finished}/{len(rows)} sections finished, {expected}/{len(rows)} as expected, in "
          f"{time.perf_counter() - t0:.1f} s wall time (fixed tick 1/60 s)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"ground": args.ground, "results": rows}, f, indent=1)
        print(f"wrote {args.json}")
    return 0 if expected == len(rows) else 1


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "course":
        return course(argv[1:])
    if argv and argv[0] == "bench":
        return bench_main(argv[1:])
    if argv and argv[0] == "inspect":
        return inspect_main(argv[1:])
    if argv and argv[0] == "gait":
        return gait_main(argv[1:])
    if argv and argv[0] == "walk":
        argv = argv[1:]
    return walk(argv)


if __name__ == "__main__":
    raise SystemExit(main())

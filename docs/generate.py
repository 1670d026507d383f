"""Regenerate every table of figures in the docs from the commands that measure them.

Usage (from the repository root, with the package installed editable)::

    python docs/generate.py                       # measure everything, then write the tables
    python docs/generate.py --bench-sizes 1 10 100
    python docs/generate.py --render-only         # rewrite the tables from docs/data/*.json
    python docs/generate.py --check               # fail if a page differs from what --render-only writes
    python docs/generate.py --bench-json PATH     # use a bench JSON you already have
    python docs/generate.py --before-after OLD.json NEW.json CODE   # speed.md's before/after table

Measuring runs, each as its own process, exactly the commands a reader can run:

- ``python -m ecs_loco --json docs/data/walk.json`` (the realism table of the headless walk),
- ``python -m ecs_loco --thesis --json docs/data/walk_thesis.json`` (the same walk under the thesis's rules),
- ``python -m ecs_loco course --json docs/data/course.json`` (the obstacle course, its mesh sections included),
- ``python -m ecs_loco course --ground mesh --section ... --json docs/data/course_mesh.json`` (the heightfield
  sections again on their triangle copies),
- ``python -m ecs_loco.bench --sizes ... --out docs/data/bench.json --plot docs/bench.png`` (speed).

Rendering writes markdown tables between marker comments in the pages::

    <!-- generated: NAME -->
    ...replaced...
    <!-- /generated -->

where NAME is one of :data:`RENDERERS`. Tables that describe the code rather than a measurement (the
tuning records, the tick order) are rendered from the installed package itself. Nothing in a marked
block is ever typed by hand: edit this script or the code, then run it.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
from collections.abc import Callable

DOCS = pathlib.Path(__file__).resolve().parent
ROOT = DOCS.parent
DATA = DOCS / "data"
MARKER = re.compile(r"(<!-- generated: (?P<name>[a-z0-9_-]+) -->\n)(?P<body>.*?)(<!-- /generated -->)", re.S)


# ----------------------------------------------------------------------------------------------- measuring

def _run(cmd: list[str], allowed: tuple[int, ...] = (0,)) -> None:
    shown = ["python", *cmd[1:]] if cmd[0] == sys.executable else cmd
    print("$ " + " ".join(shown), flush=True)
    rc = subprocess.call(cmd, cwd=ROOT)
    if rc not in allowed:
        raise SystemExit(f"{' '.join(shown)} exited with {rc}")


def _rel(path: pathlib.Path) -> str:
    return str(path.relative_to(ROOT))


def _stamp(path: pathlib.Path, command: str) -> None:
    """Record in the JSON the command that wrote it and when, for the pages to quote."""
    data = json.loads(path.read_text())
    data.setdefault("command", command)
    data["generated"] = datetime.date.today().isoformat()
    path.write_text(json.dumps(data, indent=1) + "\n")


def measure_walk(thesis: bool = False) -> None:
    name = "walk_thesis.json" if thesis else "walk.json"
    out = DATA / name
    args = ["--thesis"] if thesis else []
    _run([sys.executable, "-m", "ecs_loco", *args, "--json", _rel(out)])
    _stamp(out, " ".join(["python -m ecs_loco", *args]))


#: The heightfield sections of the course (run again on their triangle copies for course_mesh.json).
COURSE_TERRAIN_SECTIONS = ("flat", "hills", "slope15", "slope30", "rocks", "steps", "corridor", "gap", "cliff")


def measure_course() -> None:
    out = DATA / "course.json"
    # The course exits 1 when a section did not end as expected; the table then shows which.
    _run([sys.executable, "-m", "ecs_loco", "course", "--json", _rel(out)], allowed=(0, 1))
    _stamp(out, "python -m ecs_loco course")
    out = DATA / "course_mesh.json"
    picks = [a for s in COURSE_TERRAIN_SECTIONS for a in ("--section", s)]
    _run([sys.executable, "-m", "ecs_loco", "course", "--ground", "mesh", *picks, "--json", _rel(out)], allowed=(0, 1))
    _stamp(out, "python -m ecs_loco course --ground mesh --section <each heightfield section>")


def measure_bench(sizes: list[int], extra: list[str]) -> None:
    out = DATA / "bench.json"
    _run([sys.executable, "-m", "ecs_loco.bench", "--quiet", "--sizes", *map(str, sizes), *extra,
          "--out", _rel(out), "--plot", _rel(DOCS / "bench.png")])
    _stamp(out, "")
    _trim_bench(out)


def _trim_bench(path: pathlib.Path) -> None:
    """Drop the raw per-tick series (the medians the pages quote stay) so the committed JSON stays small."""
    data = json.loads(path.read_text())
    for group in ("results", "keyframe", "numpy_kernels", "naive"):
        for row in data.get(group) or []:
            for key in [k for k, v in row.items() if isinstance(v, list) and len(v) > 20]:
                del row[key]
            for key, value in list(row.items()):
                if isinstance(value, dict):
                    for k in [k for k, v in value.items() if isinstance(v, list) and len(v) > 20]:
                        del value[k]
    path.write_text(json.dumps(data, indent=1) + "\n")


# ----------------------------------------------------------------------------------------------- rendering

def _load(name: str) -> dict:
    path = DATA / name
    if not path.exists():
        raise SystemExit(f"{path} is missing: run `python docs/generate.py` to measure it")
    return json.loads(path.read_text())


def _table(header: list[str], rows: list[list[str]], align: str | None = None) -> str:
    align = align or "l" * len(header)
    rule = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _range(values: list[float]) -> str:
    lo, hi = _pct(min(values)), _pct(max(values))
    return lo if lo == hi else f"{lo} – {hi}"


def _source(data: dict, note: str = "") -> str:
    return f"\n*Written by `{data['command']}`{note} on {data.get('generated', 'an unrecorded date')}.*\n"


def _walk_rows(data: dict) -> list[list[str]]:
    rows = []
    for r in data["results"]:
        rows.append([
            r["creature"], r["scenario"],
            f"{r['progress_m']:.2f} / {r['commanded_m']:.2f}",
            f"{r['foot_skate_max_m']:.3g}", f"{r['penetration_max_m']:.3f}", f"{r['float_max_m']:.3f}",
            f"{r['stability_margin_min_m']:.3f}", _pct(r["stable_fraction"]), str(r["neighbour_violations"]),
            f"{r['reach_error_max_m']:.3g}", f"{r['tilt_error_median_deg']:.2f}",
        ])
    return rows


WALK_HEADER = ["creature", "scenario", "progress / asked (m)", "skate (m)", "penetration (m)", "float (m)",
               "margin min (m)", "stable ticks", "neighbour violations", "reach error (m)", "tilt error median (°)"]


def render_walk() -> str:
    data = _load("walk.json")
    return _table(WALK_HEADER, _walk_rows(data), "ll" + "r" * 9) + _source(data)


def render_walk_thesis() -> str:
    data = _load("walk_thesis.json")
    return _table(WALK_HEADER, _walk_rows(data), "ll" + "r" * 9) + _source(data)


def render_walk_summary() -> str:
    """The worst value of each metric over the whole walk, per creature: the claims the pages make."""
    data = _load("walk.json")
    by: dict[str, list[dict]] = {}
    for r in data["results"]:
        by.setdefault(r["creature"], []).append(r)
    rows = []
    for name, rs in by.items():
        rows.append([
            name,
            f"{max(r['foot_skate_max_m'] for r in rs):.3g}",
            f"{max(r['penetration_max_m'] for r in rs):.3f}",
            f"{max(r['float_max_m'] for r in rs):.3f}",
            str(sum(r["neighbour_violations"] for r in rs)),
            _range([r["stable_fraction"] for r in rs]),
            f"{max(r['tilt_error_median_deg'] for r in rs):.2f}",
        ])
    header = ["creature", "skate max (m)", "penetration max (m)", "float max (m)", "neighbour violations",
              "stable ticks (range over scenarios)", "tilt error median, worst scenario (°)"]
    return _table(header, rows, "lrrrrlr") + _source(data, ", summarised")


#: How the course table names the outcome at a climbing section (``ecs_loco.course.climb_outcome``).
CLIMB_SHORT = {"over the wall": "over", "along the ceiling": "along", "on the wall": "on the wall",
               "through the wall": "through", "stopped at the wall": "stopped"}


def _course_cell(r: dict) -> str:
    if "outcome" in r:
        return CLIMB_SHORT.get(r["outcome"], r["outcome"]) + ("" if r.get("as_expected") else " ✗")
    return f"{r['seconds']:.1f}" + ("" if r["finished"] else " ✗")


def render_course() -> str:
    data = _load("course.json")
    sections: list[str] = []
    by: dict[str, dict[str, dict]] = {}
    for r in data["results"]:
        if r["section"] not in sections:
            sections.append(r["section"])
        by.setdefault(r["creature"], {})[r["section"]] = r
    rows = []
    for name, secs in by.items():
        cells = [_course_cell(secs[s]) if s in secs else "–" for s in sections]
        rs = list(secs.values())
        rows.append([name, *cells,
                     _range([r["stable_fraction"] for r in rs]),
                     f"{max(r['penetration_max_m'] for r in rs):.3f}",
                     f"{max(r['foot_skate_max_m'] for r in rs):.3g}",
                     str(sum(r["neighbour_violations"] for r in rs)),
                     f"{max(r['tilt_error_median_deg'] for r in rs):.1f}",
                     str(sum(int(r.get("limb_contact_ticks", 0)) for r in rs)),
                     f"{max(r.get('limb_contact_depth_max_m', 0.0) for r in rs):.3f}"])
    header = ["creature", *sections, "stable ticks", "pen max (m)", "skate max (m)", "nb viol", "tilt° med max",
              "contact ticks", "contact max (m)"]
    results = data["results"]
    finished = sum(r["finished"] for r in results)
    note = f", {finished} of {len(results)} sections finished"
    if any("as_expected" in r for r in results):
        note += f", {sum(r.get('as_expected', r['finished']) for r in results)} as expected"
    legend = "\nSeconds to finish each section (✗: not finished"
    if any("outcome" in r for r in results):
        legend += ("; at the wall and the ceiling the outcome, ✗ where it is not the one expected of the creature: "
                   "see below")
    legend += ("; contact ticks: the ticks on which two legs of the creature touched (`limb_contact_ticks`), summed "
               "over every section of the row, and the deepest overlap")
    return (_table(header, rows, "l" + "r" * len(sections) + "lrrrrrr") + legend + ").\n" + _source(data, note))


def _missing(what: str) -> str:
    return f"*Not measured yet: `python docs/generate.py` writes {what}.*\n"


def render_course_mesh() -> str:
    """Each heightfield section on the heightfield and on its triangle copy, side by side."""
    if not (DATA / "course_mesh.json").exists():
        return _missing("`docs/data/course_mesh.json`")
    mesh = _load("course_mesh.json")
    terrain = {(r["creature"], r["section"]): r for r in _load("course.json")["results"]}
    rows = []
    same = 0
    for r in mesh["results"]:
        t = terrain.get((r["creature"], r["section"]))
        agree = t is not None and t["finished"] == r["finished"]
        same += agree
        rows.append([r["creature"], r["section"],
                     "–" if t is None else _course_cell(t), _course_cell(r),
                     "–" if t is None else f"{t['penetration_max_m']:.3f}", f"{r['penetration_max_m']:.3f}",
                     "–" if t is None else f"{t['tilt_error_median_deg']:.1f}", f"{r['tilt_error_median_deg']:.1f}",
                     "yes" if agree else "**no**"])
    header = ["creature", "section", "heightfield (s)", "triangle copy (s)", "pen (m) field", "pen (m) copy",
              "tilt° field", "tilt° copy", "same finish"]
    note = f", {same} of {len(rows)} with the same finish result as on the heightfield"
    return _table(header, rows, "llrrrrrrl") + _source(mesh, note)


def render_course_climb() -> str:
    """The wall and the ceiling: what each creature did, what is expected of it, whether it climbs."""
    data = _load("course.json")
    rows = [[r["creature"], r["section"], {True: "yes", False: "no", None: "– (no such parameter)"}[r["climb"]],
             r["outcome"], r["expected"], f"{r['top_m']:.2f}", "yes" if r["as_expected"] else "**no**"]
            for r in data["results"] if "outcome" in r]
    if not rows:
        return _missing("the wall and the ceiling into `docs/data/course.json`")
    header = ["creature", "section", "`climb`", "outcome", "expected", "highest (m)", "as expected"]
    return _table(header, rows, "lllllrl") + _source(data)


def _bench_by_n(rows: list[dict] | None) -> dict[int, dict]:
    return {r["spiders"]: r for r in rows or []}


def render_bench() -> str:
    data = _load("bench.json")
    kf, naive, npk = (_bench_by_n(data.get(k)) for k in ("keyframe", "naive", "numpy_kernels"))
    rows = []
    for r in data["results"]:
        n = r["spiders"]
        rows.append([
            f"{n:,}", f"{r['tick_ms_median']:.2f}", f"{r['tick_ms_best_block']:.2f}", f"{r['cpu_ms_median']:.2f}",
            f"{r['us_per_spider']:.1f}",
            f"{kf[n]['tick_ms_median']:.2f}" if n in kf else "–",
            f"{naive[n]['tick_ms_median']:.1f}" if n in naive else "–",
            f"{npk[n]['tick_ms_median']:.2f}" if n in npk else "–",
        ])
    header = ["spiders", "median tick (ms)", "best block (ms)", "CPU (ms)", "µs per spider",
              "keyframe baseline (ms)", "naive per-leg (ms)", "numpy kernels (ms)"]
    out = _table(header, rows, "r" * len(header))
    systems = [(n, r["systems_ms_median"]) for n, r in ((r["spiders"], r) for r in data["results"])]
    if systems:
        names = list(systems[0][1])
        out += "\nPer system, median ms a tick:\n\n" + _table(
            ["spiders", *names], [[f"{n:,}", *(f"{s[k]:.2f}" for k in names)] for n, s in systems],
            "r" * (len(names) + 1))
    if data.get("ratios"):
        out += "\n" + _table(["ratio", "value"], [[k, f"{v:.2f}"] for k, v in data["ratios"].items()], "lr")
    if data.get("targets"):
        out += "\nThe targets (median wall time of a tick, systems only):\n\n" + _table(
            ["target", "at most", "measured", "met"],
            [[t["target"], f"{t['limit']:g} {t['unit']}", "–" if t["measured"] is None else f"{t['measured']:.3g}",
              "–" if t["met"] is None else ("yes" if t["met"] else "no")] for t in data["targets"]], "lrrl")
    if data.get("scene"):
        sc = data["scene"]
        out += (f"\nThe demo-like scene (five creatures, five keyframe twins): median {sc['tick_ms_median']:.2f} ms, "
                f"best block {sc['tick_ms_best_block']:.2f} ms, CPU {sc['cpu_ms_median']:.2f} ms a tick; per system "
                + ", ".join(f"{k} {v:.2f}" for k, v in sc["systems_ms_median"].items()) + ".\n")
    if data.get("startup"):
        out += ("\nFrom launch to the first tick of that scene (and to its 60th): "
                + "; ".join(f"{k} {v['first_tick_s']:.1f} s ({v['first_second_s']:.1f} s)"
                            for k, v in data["startup"].items() if k != "background") + ".\n")
        bg = data["startup"].get("background")
        if bg and bg.get("compiled_s") is not None:
            out += (f"Compiling in the background, as the demo starts: the first tick at {bg['first_tick_s']:.1f} s "
                    f"on numpy, the compiled kernels from {bg['compiled_s']:.1f} s.\n")
    mem = data.get("memory")
    if mem:
        out += "\n" + _table(["memory", "value"], [
            ["packed arrays, per spider", f"{mem['bytes_per_spider_arrays'] / 1e3:.1f} kB"],
            ["traced (components, entities, arrays), per spider", f"{mem['bytes_per_spider_traced'] / 1e3:.1f} kB"],
            [f"RSS growth over {mem['ticks']:,} ticks ({mem.get('spiders', '?')} spiders)",
             f"{mem['rss_growth_bytes'] / 1e6:.2f} MB"],
            ["RSS growth, second half", f"{mem['rss_growth_second_half_bytes'] / 1e6:.2f} MB"],
            ["traced heap growth over the last 400 ticks", f"{mem['traced_growth_over_400_ticks_bytes']:.0f} B"],
        ], "lr")
    m = data.get("metrics")
    if m and m.get("worst"):
        out += ("\nRealism of an untimed crowd pass (worst over the crowd): "
                + ", ".join(f"`{k}` {v:.4g}" for k, v in m["worst"].items()) + ".\n")
    machine = data.get("machine", {})
    note = (f" (kernels: {data.get('kernels')}; {machine.get('cpus')} CPUs, load average "
            f"{', '.join(f'{x:.1f}' for x in machine.get('load_average') or [])})")
    return out + _source(data, note)


def render_bench_before_after() -> str:
    """Per system, the same bench command on the code before the compiled clearance and keyframe passes and now."""
    before, after = _load("bench_before.json"), _load("bench_speed.json")
    rows = []
    for label, key in (("spiders", "results"), ("keyframe", "keyframe")):
        b, a = _bench_by_n(before.get(key)), _bench_by_n(after.get(key))
        for n in sorted(set(b) & set(a)):
            names = [k for k in a[n]["systems_ms_median"] if k in b[n]["systems_ms_median"]]
            if key == "keyframe":
                names = ["KeyframePlayback"]
            cells = [f"{b[n]['systems_ms_median'][k]:.2f} / {a[n]['systems_ms_median'][k]:.2f}" for k in names]
            rows.append((f"{n:,} {label}", names,
                         [f"{b[n]['tick_ms_median']:.2f} / {a[n]['tick_ms_median']:.2f}",
                          f"{b[n]['cpu_ms_median']:.2f} / {a[n]['cpu_ms_median']:.2f}", *cells]))
    out = ""
    for label, key in (("spiders", "results"), ("keyframe", "keyframe")):
        part = [r for r in rows if r[0].endswith(label)]
        if part:
            names = part[0][1]
            out += "\n" + _table(["crowd", "tick (ms)", "CPU (ms)", *names], [[r[0], *r[2]] for r in part],
                                  "r" * (len(names) + 3))
    load = [f"{', '.join(f'{x:.1f}' for x in d.get('machine', {}).get('load_average') or [])}" for d in (before, after)]
    return (out + f"\nBefore / after, median ms a tick (wall; CPU the process time). Before: `{before['command']}` "
            f"on {before.get('code', 'the earlier code')} (load average {load[0]}); after: "
            f"{'the same command' if after['command'] == before['command'] else '`' + after['command'] + '`'} on this "
            f"code (load average {load[1]}), on {after.get('generated', 'an unrecorded date')}.\n")


def render_tuning() -> str:
    """One table per record of ``ecs_loco.systems.tuning.Tuning``, from each record's ``describe()``."""
    from ecs_loco.systems.tuning import Tuning

    out = []
    for f in dataclasses.fields(Tuning):
        record = type(f.default_factory())
        meta = {g.name: g.metadata for g in dataclasses.fields(record)}
        rows = []
        for name, default, doc in record.describe():
            m = meta[name]
            lo, hi = m.get("lo"), m.get("hi")
            left = "(" if m.get("lo_open") else "["
            rng = f"{left}{'−∞' if lo is None else lo}, {'∞' if hi is None else hi}]" if not isinstance(default, bool) else "bool"
            rows.append([f"`{name}`", f"`{default!r}`", rng, doc])
        summary = (record.__doc__ or "").strip().splitlines()[0]
        summary = re.sub(r":(?:class|mod|func|meth|data|attr):`~?([^`]+)`", r"`\1`", summary).replace("``", "`")
        # The records live in family modules; the heading names where a game imports them from.
        out.append(f"### `{f.name}`: `{Tuning.__module__}.{record.__name__}`\n\n{summary}\n\n"
                   + _table(["field", "default", "range", "what it does"], rows, "lrll"))
    return "\n".join(out) + "\n*Written by `python docs/generate.py` from `ecs_loco.systems.tuning.Tuning`.*\n"


def render_tick_order() -> str:
    """The tick order from ``ecs_loco.systems.order``, with the optional library systems, and each one's ``reads``/``writes``."""
    from ecs_loco.systems import order
    from ecs_loco.systems.autopilot import AutopilotSystem
    from ecs_loco.systems.colliders import COLLIDER_PRIORITY, ColliderUpdate

    systems = [(cls, prio, "") for cls, prio in order.PRIORITY.items()]
    systems += [(AutopilotSystem, order.AUTOPILOT_PRIORITY, " (optional)"),
                (ColliderUpdate, COLLIDER_PRIORITY, " (optional)")]
    rows = []
    for cls, prio, note in sorted(systems, key=lambda s: -s[1]):
        reads = ", ".join(f"`{x}`" for x in getattr(cls, "reads", ())) or "–"
        writes = ", ".join(f"`{x}`" for x in getattr(cls, "writes", ())) or "–"
        rows.append([str(prio), f"`{cls.__name__}`{note}", f"`{cls.__module__}`", reads, writes])
    return (_table(["priority", "system", "module", "reads", "writes"], rows, "rllll")
            + "\n*Written by `python docs/generate.py` from `ecs_loco.systems.order` and each system's "
              "`reads`/`writes`.*\n")


def render_demo_keys() -> str:
    """The demo's key table, from the help panel it draws (``demo_game.hud.HELP``)."""
    from demo_game.hud import HELP

    rows = [[f"`{k}`", d.replace("|", "\\|")] for k, d in HELP]
    return _table(["key", "action"], rows) + "\n*Written by `python docs/generate.py` from `demo_game.hud.HELP`.*\n"


def render_demo_switches() -> str:
    """The F-keys and the ``Body`` switch each toggles, from ``demo_game.features.FEATURES``."""
    from demo_game.features import FEATURES

    rows = [[f"`{f.key}`", f"`{f.switch}`", f.title, " ".join(f.lines)] for f in FEATURES]
    return (_table(["key", "`Body` switch", "behaviour", "what it does, what to look at"], rows)
            + "\n*Written by `python docs/generate.py` from `demo_game.features.FEATURES`.*\n")


def render_creatures() -> str:
    """The reference creatures, from their specs (``ecs_loco.creatures.REFERENCE_CREATURES``)."""
    from ecs_loco.creatures import REFERENCE_CREATURES, reference_creature

    keys = ("step_size", "step_height", "movement_speed", "ride_height")
    rows = []
    for name in REFERENCE_CREATURES:
        spec = reference_creature(name)
        joints = sorted({len(limb.rest_joints) for limb in spec.limbs})
        rows.append([f"`{name}`", str(spec.sections), str(len(spec.limbs)), ", ".join(map(str, joints)),
                     f"{spec.body_weight:g}", *(f"{spec.params[k]:g}" if k in spec.params else "default" for k in keys)])
    header = ["creature", "sections", "legs", "joints a leg", "body weight", *(f"`{k}`" for k in keys)]
    return (_table(header, rows, "lrrrrrrrr")
            + "\n*Written by `python docs/generate.py` from `ecs_loco.creatures.reference_creature`.*\n")


def _help(*module_args: str) -> str:
    env = {**os.environ, "COLUMNS": "110"}
    text = subprocess.run([sys.executable, "-m", *module_args, "--help"], cwd=ROOT, env=env, check=True,
                          capture_output=True, text=True).stdout
    return "```text\n" + text.rstrip() + "\n```\n"


RENDERERS: dict[str, Callable[[], str]] = {
    "walk": render_walk,
    "walk-thesis": render_walk_thesis,
    "walk-summary": render_walk_summary,
    "course": render_course,
    "course-mesh": render_course_mesh,
    "course-climb": render_course_climb,
    "bench": render_bench,
    "bench-before-after": render_bench_before_after,
    "tuning": render_tuning,
    "tick-order": render_tick_order,
    "creatures": render_creatures,
    "demo-keys": render_demo_keys,
    "demo-switches": render_demo_switches,
    "help-demo": lambda: _help("demo_game"),
    "help-walk": lambda: _help("ecs_loco"),
    "help-course": lambda: _help("ecs_loco", "course"),
    "help-bench": lambda: _help("ecs_loco.bench"),
}


def render(check: bool = False) -> int:
    """Rewrite every marked block in docs/*.md; with ``check``, only report the pages that would change."""
    stale = []
    seen = set()
    for page in sorted(DOCS.rglob("*.md")):
        text = page.read_text()

        def fill(m: re.Match) -> str:
            name = m.group("name")
            if name not in RENDERERS:
                raise SystemExit(f"{page.relative_to(DOCS)}: unknown generated block {name!r}; known: {sorted(RENDERERS)}")
            seen.add(name)
            return m.group(1) + "\n" + RENDERERS[name]() + "\n" + m.group(4)

        new = MARKER.sub(fill, text)
        if new != text:
            stale.append(page.relative_to(DOCS))
            if not check:
                page.write_text(new)
    for page in stale:
        print(f"{'stale' if check else 'wrote'}: docs/{page}")
    unused = sorted(set(RENDERERS) - seen)
    if unused:
        print(f"note: no page shows {', '.join(unused)}")
    if check and stale:
        print("the docs' generated tables are out of date: run `python docs/generate.py --render-only`")
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python docs/generate.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--render-only", action="store_true", help="measure nothing; rewrite tables from docs/data")
    parser.add_argument("--check", action="store_true", help="measure nothing; exit 1 if a page is out of date")
    parser.add_argument("--skip", nargs="*", default=[], choices=("walk", "walk-thesis", "course", "bench"),
                        help="measurements to leave as they are in docs/data")
    parser.add_argument("--bench-json", metavar="PATH", help="an existing `python -m ecs_loco.bench` JSON to use")
    parser.add_argument("--before-after", nargs=3, metavar=("BEFORE", "AFTER", "CODE"),
                        help="two `python -m ecs_loco.bench` JSONs of one command, on earlier code (CODE names it) "
                             "and on this code, for the before/after table of docs/speed.md")
    parser.add_argument("--bench-sizes", type=int, nargs="+", default=[1, 10, 100],
                        help="crowd sizes for the bench (the full default of the bench is slow)")
    parser.add_argument("--bench-args", nargs=argparse.REMAINDER, default=[],
                        help="further arguments for `python -m ecs_loco.bench` (last on the line)")
    args = parser.parse_args(argv)
    if args.bench_json and not pathlib.Path(args.bench_json).is_file():
        parser.error(f"--bench-json: no such file {args.bench_json!r}")
    if args.before_after and not (args.render_only or args.check):
        for src, name in zip(args.before_after[:2], ("bench_before.json", "bench_speed.json")):
            shutil.copyfile(src, DATA / name)
            _stamp(DATA / name, "")
            _trim_bench(DATA / name)
        data = json.loads((DATA / "bench_before.json").read_text())
        data["code"] = args.before_after[2]
        (DATA / "bench_before.json").write_text(json.dumps(data, indent=1) + "\n")
        return render()
    if not (args.render_only or args.check):
        DATA.mkdir(exist_ok=True)
        if "walk" not in args.skip:
            measure_walk()
        if "walk-thesis" not in args.skip:
            measure_walk(thesis=True)
        if "course" not in args.skip:
            measure_course()
        if args.bench_json:
            shutil.copyfile(args.bench_json, DATA / "bench.json")
            _stamp(DATA / "bench.json", "")
            _trim_bench(DATA / "bench.json")
        elif "bench" not in args.skip:
            measure_bench(args.bench_sizes, args.bench_args)
    return render(check=args.check)


if __name__ == "__main__":
    sys.exit(main())

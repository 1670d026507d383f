"""The beyond-the-thesis features as the demo shows them: switches, keys, explanations (no GL).

Each :class:`Feature` names a :class:`components.Body` switch, the key that
toggles it on every procedural creature of the demo, a short HUD label and
the few lines of the ``I`` panel saying what it does and what to look at.
:data:`NOTES` adds the behaviours that have no switch (turning in place) and
the demo's own footstep dust. The text lives here only, so the tests can
check that every switch is explained.
"""

from __future__ import annotations

from typing import NamedTuple

from ecs_loco.creatures import THESIS_RULES


class Feature(NamedTuple):
    switch: str  # the Body field (and ``Simulation.set_params`` keyword)
    key: str  # key label, as the help panel shows it
    label: str  # short HUD name
    title: str  # panel heading
    lines: tuple[str, ...]  # what it does, what to look at


FEATURES: tuple[Feature, ...] = (
    Feature("stable_lift", "F1", "lift", "stable lift-off",
            ("A leg lifts only if the feet left planted keep the centre of mass inside their",
             "support polygon by a margin; waiting legs queue, longest-waiting first.",
             "Look: support view (9), amber ticks mark held legs (gated: 7+ legs, or 4 with F6).")),
    Feature("speed_gait", "F2", "gait", "speed-aware gait",
            ("Duty factor and step timing follow the speed: a slow walk keeps most feet down,",
             "a sprint (Shift) turns into a trot-like or tripod-like rhythm without legs syncing.",
             "Look: walk, then sprint; off, the step rhythm stays the same at every speed.")),
    Feature("adaptive_steps", "F3", "steps", "adaptive steps",
            ("Footholds are chosen by score (slope, edge distance, reach, holes) instead of the",
             "first ray hit; swings rise over obstacles and step-ups; bad ground ahead slows it.",
             "Look: targets view (5) colours each target by its score, red poor to green good.")),
    Feature("multi_joint_ik", "F4", "fabrik", "multi-joint IK",
            ("Limbs of five or more joints are solved by batched FABRIK (iteration cap) that",
             "keeps the bend the hint asks for, instead of two bones plus rigid inner joints.",
             "Look: a long-legged --model (M) reaches its footholds with the whole chain.")),
    Feature("joint_limits", "F5", "limits", "joint limits",
            ("Every solver keeps each joint within its hinge range or cone, so knees never",
             "fold backwards and hips never swing through the body.",
             "Look: knees within range; the defaults are generous, ordinary walking never nears them.")),
    Feature("crawl", "F6", "crawl", "quadruped crawl",
            ("Four-legged creatures walk one leg at a time (left hind, left fore, right hind,",
             "right fore), swaying over the three feet that stay down before each lift.",
             "Look: a mech or crab walking in the support view (9); off, two legs swing at once.")),
)

#: Behaviours without a switch, and the demo's own visual aids (title, lines).
NOTES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("turning in place", ("Q / E without W: the feet are re-seated around the pivot, without stutter.",)),
    ("footstep dust (G)", ("A puff where each foot lands: the footstep events a game can listen to.",)),
)

SWITCHES: tuple[str, ...] = tuple(f.switch for f in FEATURES)
BY_KEY: dict[str, Feature] = {f.key: f for f in FEATURES}
BY_SWITCH: dict[str, Feature] = {f.switch: f for f in FEATURES}


def thesis_state() -> dict[str, bool]:
    """Every switch off: the thesis's behaviour, corrected (the switches of ``ecs_loco.creatures.THESIS_RULES``)."""
    return {s: THESIS_RULES[s] for s in SWITCHES}


def default_state() -> dict[str, bool]:
    """The library's defaults (``components.Body``): every switch on."""
    from ecs_loco.components import Body

    return {s: bool(Body._fields[s].default) for s in SWITCHES}


def status_line(state: dict[str, bool]) -> str:
    """The HUD's compact switch line, e.g. ``F1 lift ON  F2 gait off ...``."""
    parts = [f"{f.key} {f.label} {'ON' if state[f.switch] else 'off'}" for f in FEATURES]
    return "  ".join(parts)


def panel_text() -> list[str]:
    """The explanation panel, one string per line (headings end with a colon)."""
    out = ["What to look at (I hides this panel; --thesis starts with F1-F6 off)"]
    for f in FEATURES:
        out.append(f"{f.key}  {f.title}:")
        out.extend("      " + s for s in f.lines)
    for title, lines in NOTES:
        out.append(f"{title}:")
        out.extend("      " + s for s in lines)
    return out

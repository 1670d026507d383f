"""What the leg clearance tries, in what order: the moments, candidates and routes of a foreseen step.

Not a processor: :class:`~ecs_loco.systems.stepping.clearance.LegClearance` asks
:func:`search_plan` for the plan of its :class:`~ecs_loco.systems.tuning.ClearanceTuning`
once and keeps it while the tuning is the same record. Everything here depends on
the tuning alone (no world state), so the plan of one tuning serves every call;
the numbers are documented on the tuning record and in
:mod:`ecs_loco.systems.stepping.clearance`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.tuning import ClearanceTuning

__all__ = ["SearchPlan", "Stage", "candidate_order", "search_plan"]


def candidate_order(tuning: ClearanceTuning) -> list[tuple[float, int]]:
    """``(fraction of the step's length, sideways stage)`` of a step's candidates, in the order they are tried."""
    out = []
    for f in np.linspace(1.0, tuning.shortest, tuning.shorten_steps + 1):
        out.append((float(f), 0))
        for k in range(1, tuning.side_stages + 1):
            out += [(float(f), k), (float(f), -k)]
    return out


@dataclass(frozen=True, slots=True, eq=False)
class Stage:
    """One batch of ``(candidate, route)`` entries measured together, as index arrays.

    ``fraction`` ``(C,)`` and ``sideways`` ``(C,)`` the length share and
    sideways stage of the ``C`` candidates the batch uses; ``moved`` ``(c,)``
    those of them not the step as aimed (shortened or moved aside) and
    ``full_length`` ``(c,)`` which of those keep the full length;
    ``entry_candidate`` ``(E,)`` (into the ``C``) and ``entry_route`` ``(E,)``
    each entry's candidate and route, in the order tried; ``candidate`` ``(C,)`` the ``C`` candidates' places
    in :func:`candidate_order`.
    """

    fraction: np.ndarray
    sideways: np.ndarray
    moved: np.ndarray
    full_length: np.ndarray
    entry_candidate: np.ndarray
    entry_route: np.ndarray
    candidate: np.ndarray


@dataclass(frozen=True, slots=True, eq=False)
class SearchPlan:
    """The moments a step is foreseen at and the batches its candidates are measured in (:func:`search_plan`).

    ``moments`` ``(S',)`` each moment as a share of the step's duration (the
    swing's samples and the one after landing, twice); ``moving`` ``(S',)`` 1
    where the bodies move on at the pace asked, 0 where they are held;
    ``held`` the held moments' indices; ``landing`` the index of the moment
    the step lands with the bodies moving on (at exactly its duration); ``waves`` the moment indices measured
    in turn (two waves with the shortcuts, else one of every moment) and
    ``wave_progress`` each wave's progress along the arc; ``rest`` the moments
    not in the first wave; ``stages`` and ``route_lift``, ``route_lean`` the
    batches tried for every step; ``forced``, ``forced_lift``, ``forced_lean``
    those tried for a step that goes anyway (empty where the tuning has no
    raise or no lean).
    """

    moments: np.ndarray
    moving: np.ndarray
    held: np.ndarray
    landing: int
    waves: tuple[np.ndarray, ...]
    wave_progress: tuple[np.ndarray, ...]
    rest: np.ndarray
    stages: tuple[Stage, ...]
    route_lift: np.ndarray
    route_lean: np.ndarray
    forced: tuple[Stage, ...]
    forced_lift: np.ndarray
    forced_lean: np.ndarray


def _stage(cands: list[tuple[float, int]], entries: list[tuple[int, int]]) -> Stage:
    used = sorted({c for c, _ in entries})
    fraction = np.array([cands[c][0] for c in used])
    sideways = np.array([cands[c][1] for c in used])
    moved = np.flatnonzero((fraction < 1.0) | (sideways != 0))
    slot = {c: u for u, c in enumerate(used)}
    return Stage(fraction, sideways, moved, fraction[moved] >= 1.0, np.array([slot[c] for c, _ in entries]),
                 np.array([m for _, m in entries]), np.array(used, np.int64))


def search_plan(tuning: ClearanceTuning, shortcuts: bool) -> SearchPlan:
    """The :class:`SearchPlan` of ``tuning``; ``shortcuts``: the moments in two waves (else one).

    The step as aimed comes first, then the other candidates of each length in
    turn; at each length the candidates swung straight up (at the step height,
    then ``lift_raise`` higher) before the leaning ones.
    """
    S = tuning.swing_samples
    once = np.concatenate([np.arange(1, S + 1) / S, [1.0 + tuning.after_landing]])
    moments = np.concatenate([once, once])
    moving = np.concatenate([np.ones(len(once)), np.zeros(len(once))])
    Sp = len(moments)
    after = len(once) - 1
    waves = (np.array([after]), np.array([j for j in range(Sp) if j != after])) if shortcuts else (np.arange(Sp),)
    progress = np.minimum(moments, 1.0)
    cands = candidate_order(tuning)
    lengths = list(dict.fromkeys(length for length, _ in cands))
    # The ways a candidate is swung: (factor on the step height, lean stages across the step).
    routes = [(1.0, 0), (tuning.lift_raise, 0)]
    for k in range(1, tuning.lean_stages + 1):
        routes += [(1.0, k), (1.0, -k)]
    upright = [m for m, r in enumerate(routes) if r[1] == 0]
    leaning = [m for m, r in enumerate(routes) if r[1] != 0]
    entries = []
    for f in lengths:
        same = [c for c in range(len(cands)) if cands[c][0] == f]
        entries += [(c, m) for c in same for m in upright] + [(c, m) for c in same for m in leaning]
    stages = [entries[:1]]
    for e in entries[1:]:
        if len(stages) > 1 and cands[stages[-1][-1][0]][0] == cands[e[0]][0]:
            stages[-1].append(e)
        else:
            stages.append([e])
    # A step that goes anyway is also tried swung higher and leaning at once (over and around).
    both = []
    if tuning.lean_stages > 0 and tuning.lift_raise > 1.0:
        raised = [(tuning.lift_raise, k) for k in range(1, tuning.lean_stages + 1)]
        both = [r for k in raised for r in (k, (k[0], -k[1]))]
    forced = [[(c, m) for c in range(len(cands)) if cands[c][0] == f for m in range(len(both))] for f in lengths]
    return SearchPlan(
        moments, moving, np.flatnonzero(moving == 0.0), S - 1, waves, tuple(progress[wv] for wv in waves),
        np.setdiff1d(np.arange(Sp), waves[0]), tuple(_stage(cands, st) for st in stages if st),
        np.array([r[0] for r in routes]), np.array([r[1] for r in routes], np.float64) * tuning.lean,
        tuple(_stage(cands, st) for st in forced if st) if both else (),
        np.array([r[0] for r in both]), np.array([r[1] for r in both], np.float64) * tuning.lean,
    )

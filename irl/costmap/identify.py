"""Whether the demonstrations identify a body part's costmap, with the evidence.

A learned radius for a part of h is the distance the demonstrators did not go below. That is
a kept distance only if they *avoided* the part: a handshake's hand never goes near the
partner's head, so its closest approach to the head (0.66 m on real handshakes) is where the
task put the hand, not a distance anyone kept, and a sphere of that size covers the arm's start.

Rule (:func:`identify_part`): a part is **identified** when the reward shows a boundary (the
robust psi found a supported step: a radius was learned) **and**

* it is the **goal part**, the partner's joint that the task's goal is placed next to (h's end
  effector, the paper's costmap: the goal is r's hand at the kept distance from it), or
* at least :data:`MIN_RESPECTING` demonstrations **respect** its boundary: at most
  :data:`MAX_BELOW_SHARE` of them come
  closer than the reward's boundary cell (a kept distance is one nobody goes below; a handshake's
  closest approaches to the head spread below any boundary the reward draws), or
* the demonstrations **avoid** it: in at least :data:`MIN_AVOIDING` demonstrations (and
  :data:`MIN_AVOIDING_SHARE` of them) the closest approach to the part is larger than that of a
  **counterfactual** motion by more than :data:`AVOID_MARGIN_M`.

The counterfactual is the goal-directed motion that ignores the part: the straight path from r's
start to the goal the task would have given without the part, walked with the demonstration's
own progress (its share of the start-to-goal distance covered at each frame). That goal lies in
the direction of the demonstration's goal from h's goal part (at its final frame), at the task's
typical distance from it (the median over the demonstrations). A demonstrator who bends the path
around the part, or whose goal was pushed away from the part, comes measurably farther than
this counterfactual; one who ignores the part comes as close as it. Margin: 3 cm, above the 2 cm
by which two cameras disagree on one event (mocap-data.md §9).

Known limit: the goal part is identified by definition (its radius is the goal's distance);
a task whose demonstrators neither bend nor move their goal for a part never identifies it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

__all__ = [
    "AVOID_MARGIN_M",
    "MAX_BELOW_SHARE",
    "MIN_AVOIDING",
    "MIN_AVOIDING_SHARE",
    "MIN_RESPECTING",
    "Identification",
    "counterfactual_closest",
    "identify_part",
]

#: [m] a demonstration avoids a part when it stays this much farther than the counterfactual.
AVOID_MARGIN_M = 0.03
#: Fewest avoiding demonstrations for a part to be identified.
MIN_AVOIDING = 2
#: Smallest share of avoiding demonstrations for a part to be identified.
MIN_AVOIDING_SHARE = 0.05
#: Largest share of demonstrations below the boundary cell of a respected boundary.
MAX_BELOW_SHARE = 0.05
#: Fewest demonstrations for a respected boundary to mean anything (one demonstration respects
#: every boundary drawn at its own closest approach).
MIN_RESPECTING = 5


@dataclasses.dataclass(frozen=True)
class Identification:
    """Whether a part's radius is a kept distance, and why.

    Attributes:
        identified: The part is avoided (or is the goal part) and the reward has a boundary.
        reason: One line saying why (or why not).
        goal_part: The part is the one the goal is placed next to.
        n_avoiding: Demonstrations whose closest approach beats the counterfactual's by
            :data:`AVOID_MARGIN_M`.
        n_demos: Demonstrations compared.
        median_gain_m: [m] median of (closest approach - counterfactual's closest approach).
        max_gain_m: [m] largest such gain.
        n_below: Demonstrations closer than the reward's boundary cell.
    """

    identified: bool
    reason: str
    goal_part: bool
    n_avoiding: int
    n_demos: int
    median_gain_m: float
    max_gain_m: float
    n_below: int = 0

    def to_dict(self) -> dict[str, object]:
        """JSON-ready evidence for radii.json."""
        return {
            "identified": self.identified,
            "reason": self.reason,
            "goal_part": self.goal_part,
            "avoiding_demos": self.n_avoiding,
            "demos_compared": self.n_demos,
            "median_gain_m": round(self.median_gain_m, 4)
            if np.isfinite(self.median_gain_m)
            else None,
            "max_gain_m": round(self.max_gain_m, 4) if np.isfinite(self.max_gain_m) else None,
            "margin_m": AVOID_MARGIN_M,
            "demos_below_boundary": self.n_below,
        }


def counterfactual_closest(
    r_hand: npt.ArrayLike, part: npt.ArrayLike, goal: npt.ArrayLike, cf_goal: npt.ArrayLike
) -> tuple[float, float]:
    """(demonstration's, counterfactual's) closest approach to a part [m].

    Args:
        r_hand: (T, 3) [m] r's end effector over the demonstration.
        part: (T, 3) [m] h's part at the same frames.
        goal: (3,) [m] the demonstration's goal (its progress is measured towards it).
        cf_goal: (3,) [m] the counterfactual's goal.
    """
    r = np.asarray(r_hand, dtype=np.float64)
    p = np.asarray(part, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    start = r[0]
    span = max(float(np.linalg.norm(start - g)), 1e-9)
    progress = np.clip(1.0 - np.linalg.norm(r - g, axis=1) / span, 0.0, 1.0)  # (T,)
    progress = np.maximum.accumulate(progress)  # the straight path does not walk back
    cf = start + progress[:, None] * (np.asarray(cf_goal, dtype=np.float64) - start)
    return float(np.linalg.norm(r - p, axis=1).min()), float(np.linalg.norm(cf - p, axis=1).min())


def identify_part(
    demos: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    *,
    goal_part: bool,
    has_boundary: bool = True,
    n_below: int = 0,
) -> Identification:
    """Identification of one part from its demonstrations (module docstring).

    Args:
        demos: Per demonstration (r_hand (T, 3), part (T, 3), goal (3,), goal part's position
            at the last frame (3,)) [m].
        goal_part: The part is the goal part.
        has_boundary: The reward showed a (supported) boundary.
        n_below: Demonstrations closer than its boundary cell (``RadiusEstimate.n_below``).
    """
    gains = []
    if demos:
        offsets = [float(np.linalg.norm(g - gp)) for _, _, g, gp in demos]
        typical = float(np.median(offsets))
        for (r, p, g, gp), off in zip(demos, offsets, strict=True):
            direction = (g - gp) / off if off > 1e-9 else np.zeros(3)
            cf_goal = gp + typical * direction
            d, d_cf = counterfactual_closest(r, p, g, cf_goal)
            gains.append(d - d_cf)
    a = np.asarray(gains, dtype=np.float64)
    n = int(a.size)
    n_avoid = int(np.sum(a > AVOID_MARGIN_M))
    med = float(np.median(a)) if n else float("nan")
    top = float(a.max()) if n else float("nan")
    avoided = n_avoid >= max(MIN_AVOIDING, MIN_AVOIDING_SHARE * n)
    if not has_boundary:
        ok, why = False, "the learned reward shows no supported boundary"
    elif goal_part:
        ok, why = True, "the goal part: the task's goal is placed next to it"
    elif n >= MIN_RESPECTING and n_below <= MAX_BELOW_SHARE * n:
        ok, why = (
            True,
            (f"respected: {n_below} of {n} demonstrations come closer than the reward's boundary"),
        )
    elif avoided:
        ok, why = (
            True,
            (
                f"avoided: {n_avoid} of {n} demonstrations stay more than {100 * AVOID_MARGIN_M:.0f} cm "
                "farther than the goal-directed path would come"
            ),
        )
    else:
        ok, why = (
            False,
            (
                f"not avoided: only {n_avoid} of {n} demonstrations stay more than "
                f"{100 * AVOID_MARGIN_M:.0f} cm farther than the goal-directed path would come "
                f"(needed {max(MIN_AVOIDING, int(np.ceil(MIN_AVOIDING_SHARE * n)))}) and "
                + (
                    f"{n_below} come closer than the reward's boundary (allowed "
                    f"{int(MAX_BELOW_SHARE * n)})"
                    if n >= MIN_RESPECTING
                    else f"{n} demonstrations cannot show a respected boundary (needed "
                    f"{MIN_RESPECTING})"
                )
                + ": the radius is where the task put the hand, not a kept distance"
            ),
        )
    return Identification(ok, why, goal_part, n_avoid, n, med, top, int(n_below))

"""Script a new task in Python: "hand over scissors", learned from demonstrations of NTU A056.

The same thing as a task file, built with the Python API: generate (or point at) recordings,
describe the task with :class:`mjcost.Task`, and run it with :func:`mjcost.run_task` (only
the public API of ``irl`` and ``mjcost``).

    python examples/new_task.py --out runs/scissors [--data DIR] [--quick]

Without ``--data`` it writes synthetic NTU recordings whose demonstrators keep 0.3 m from the
partner's hand, so the learned radius can be checked against the truth.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from irl import write_synthetic_corpus
from mjcost import IrlSection, PlannerSection, RenderSection, Task, TaskSection, run_task

_HERE = Path(__file__).resolve().parent
_TRUTH = 0.3  # [m] distance the synthetic demonstrators keep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs") / "hand_over_scissors")
    ap.add_argument("--data", type=Path, help="directory of A056 .skeleton files")
    ap.add_argument("--quick", action="store_true", help="small sizes, no video")
    args = ap.parse_args()

    data = args.data
    if data is None:
        data = args.out / "data"
        n = 12 if args.quick else 40
        write_synthetic_corpus(data, {56: _TRUTH}, n_demos=n, rng=np.random.default_rng(0))
    task = Task(
        task=TaskSection(name="hand over scissors", actions=(56,), data_dir=str(data.resolve())),
        irl=IrlSection(bootstrap=3 if args.quick else 20),
        planner=PlannerSection(recordings=1),
        render=RenderSection(enabled=not args.quick, camera="side"),
    )
    report = run_task(task, args.out)
    print(f"learned radius {report.radius_m:.2f} m (synthetic truth {_TRUTH:.2f} m)")
    print(f"report: {report.report_md}")
    # The same task as a file others can run with `mjcost run`:
    (args.out / "hand_over_scissors.toml").write_text(task.to_toml())


if __name__ == "__main__":
    main()

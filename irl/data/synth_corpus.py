"""A synthetic corpus on disk: demonstrations per action, unique NTU names, any format."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from irl.data.actions import action_name
from irl.data.synth_demo import synth_recording
from irl.data.synth_formats import write_synthetic
from irl.data.synth_names import synth_name
from irl.data.synth_options import SynthOptions
from irl.errors import InvalidParameterError


def write_synthetic_corpus(
    out_dir: str | Path,
    radii: Mapping[int, float],
    *,
    n_demos: int = 50,
    rng: np.random.Generator,
    options: SynthOptions | None = None,
    format: str = "ntu",
    keep_m: Mapping[int, Mapping[str | int, float]] | None = None,
    cameras: int | None = None,
) -> list[Path]:
    """Write ``n_demos`` synthetic recordings per action as NTU ``.skeleton`` files.

    ``format="c3d"``, ``"bvh"`` or ``"rosbag"`` records the same demonstrations as C3D files,
    BVH pairs or ROS 2 bags instead (:func:`irl.data.synth_formats.write_synthetic`).

    Args:
        out_dir: Output directory (created if missing).
        radii: Action id -> kept distance [m] of that action's demonstrations.
        n_demos: Files per action.
        rng: Random generator.
        options: Properties of real capture to add (default: none, the clean corpus); each
            demonstrator keeps :meth:`SynthOptions.kept_distance` of its action's radius.
        keep_m: Action id -> further kept distances from other joints of the partner (see
            :func:`synth_recording`).
        cameras: Record the corpus with this many cameras (:func:`synth_name`); None: any of
            the dataset's.

    Returns:
        The written files, named ``SsssCcccPpppRrrrAaaa.skeleton`` (unique names).

    Raises:
        InvalidParameterError: ``n_demos`` < 1, an unknown action or a bad radius.
    """
    if n_demos < 1:
        raise InvalidParameterError(f"n_demos must be >= 1, got {n_demos}")
    for aid, radius in radii.items():
        action_name(aid)  # validates the id
        if not 0.0 < float(radius) <= 1.0:
            raise InvalidParameterError(f"radius of action {aid} must be in (0, 1] m, got {radius}")
    opts = SynthOptions() if options is None else options
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    used = {
        p.stem.split("_")[0]
        for p in out.glob("*")
        if p.suffix in (".skeleton", ".c3d", ".bvh") or (p / "metadata.yaml").is_file()
    }
    written: list[Path] = []
    for aid, radius in radii.items():
        for _ in range(n_demos):
            for _tries in range(1000):
                name = synth_name(aid, rng, cameras)
                if str(name) not in used:
                    break
            else:  # pragma: no cover - 32*3*106*2 names per action
                raise InvalidParameterError(f"ran out of unique file names for action {aid}")
            used.add(str(name))
            kept = opts.kept_distance(radius, rng)
            keep = None if keep_m is None else keep_m.get(aid)
            rec = synth_recording(kept, rng, action=aid, name=name, options=opts, keep_m=keep)
            written += write_synthetic(out, str(name), rec, format, rng)
    return written

"""Levelling per camera (issue 23): the up direction of each camera group beside today's
per-recording estimate, on synthetic corpora with a known pitch per camera.

Each corpus has ``--cameras`` cameras (NTU setup and camera in the file name) with a pitch of
N(17, 3) deg and a roll of N(0, 2) deg each, ``--per-camera`` handshake recordings per camera,
Kinect foot glitches (``SynthOptions.foot_glitch``: a foot or ankle jumps 0.15-0.5 m in about
8 % of each actor's frames, 1 cm extra foot jitter) and both people leaning in by up to 10 deg,
plus the default messiness (inferred joints, dropped frames, spurious bodies). Per estimator it
prints the worst and mean error to the truth (the up direction the generator tilted the people
by) and the worst spread of one camera's estimates (the largest angle between two of them):

* ``naive``: ``irl.data.level.estimate_up`` on each recording's two actors (the estimate before
  issue 23: feet plane when its second spread passes 0.05 m, else the mean spine);
* ``spine``: the mean spine direction of each recording's actors;
* ``alone``: ``irl.data.levelling`` on each recording alone (glitches out, stance feet, IRLS);
* ``camera``: ``irl.data.levelling`` per camera group, every recording levelled by its group.

Targets: every estimate within 2 deg of the truth, same-camera estimates within 2 deg.

Run by hand::

    .venv/bin/python benchmarks/bench_levelling.py                 # 5 corpora x 6 cameras x 6
    .venv/bin/python benchmarks/bench_levelling.py --corpora 2     # quicker
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from irl.data.demos import two_person_demo
from irl.data.level import estimate_up
from irl.data.levelling import level_groups
from irl.data.recording import NtuName
from irl.data.synth import SynthOptions, synth_recording
from irl.errors import MjcostError


def _deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(
        np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
    )


def corpus(seed: int, cameras: int, per_camera: int, lean: float, glitch: float):
    """[(recording, actors, true up)] of one corpus."""
    rng = np.random.default_rng([seed, 23])
    opts = SynthOptions(
        camera_pitch_deg=(17.0, 3.0), camera_seed=seed, foot_glitch=glitch, lean_deg=lean
    )
    out = []
    for c in range(cameras):
        setup, camera = 1 + c // 3, 1 + c % 3
        for k in range(per_camera):
            name = NtuName(setup, camera, 1 + k, 1, 58)
            rec = synth_recording(0.15, rng, action=58, name=name, options=opts)
            try:
                demo = two_person_demo(rec)
            except MjcostError:
                continue
            up = rec.extra["synth_tilt"] @ np.array([0.0, 1.0, 0.0])
            out.append((rec, [demo.robot_body, demo.human_body], up))
    return out


def run(args: argparse.Namespace) -> None:
    err: dict[str, list[float]] = {"naive": [], "spine": [], "alone": [], "camera": []}
    spread: dict[str, list[float]] = {k: [] for k in err}
    methods: dict[str, int] = {}
    for seed in range(args.corpora):
        recs = corpus(seed, args.cameras, args.per_camera, args.lean, args.glitch)
        keys, groups, alone = level_groups([(r, b) for r, b, _ in recs])
        est: dict[str, list[np.ndarray]] = {k: [] for k in err}
        for (rec, bodies, _), key, own in zip(recs, keys, alone, strict=True):
            est["naive"].append(estimate_up(rec, bodies).up)
            est["spine"].append(_spine(rec, bodies))
            est["alone"].append(own.up if own is not None else np.full(3, np.nan))
            est["camera"].append(groups[key].level.up)
        for g in groups.values():
            methods[g.level.method] = methods.get(g.level.method, 0) + 1
        for name, ups in est.items():
            for (_, _, truth), u in zip(recs, ups, strict=True):
                err[name].append(_deg(u, truth))
            for key in set(keys):
                member = [u for k, u in zip(keys, ups, strict=True) if k == key]
                worst = max((_deg(a, b) for a, b in itertools.combinations(member, 2)), default=0.0)
                spread[name].append(worst)
    print(
        f"{args.corpora} corpora x {args.cameras} cameras x {args.per_camera} recordings; pitch "
        f"N(17, 3) deg per camera, lean up to {args.lean:g} deg, foot glitch {args.glitch:g}; "
        f"camera groups by method: {methods}"
    )
    print(
        f"{'estimator':10s} {'worst err':>10s} {'mean err':>9s} {'worst spread':>13s} {'<=2 deg':>8s}"
    )
    for name, values in err.items():
        e, s = np.asarray(values), np.asarray(spread[name])
        print(
            f"{name:10s} {np.nanmax(e):9.2f}° {np.nanmean(e):8.2f}° {s.max():12.2f}° "
            f"{100 * np.mean(e <= 2.0):7.0f}%"
        )


def _spine(rec, bodies) -> np.ndarray:
    s = rec.xyz[:, bodies, 20] - rec.xyz[:, bodies, 0]
    ok = rec.valid_joints()[:, bodies][..., 0] & rec.valid_joints()[:, bodies][..., 20]
    u = s[ok].sum(axis=0)
    return u / np.linalg.norm(u)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--corpora", type=int, default=5)
    p.add_argument("--cameras", type=int, default=6)
    p.add_argument("--per-camera", type=int, default=6)
    p.add_argument("--lean", type=float, default=10.0, help="lean-in up to [deg] (default 10)")
    p.add_argument("--glitch", type=float, default=0.08, help="foot glitch rate (default 0.08)")
    run(p.parse_args())


if __name__ == "__main__":
    main()

"""Probe mjcost as a hostile but fair user would; count tried, clean errors, tracebacks, hangs.

    .venv/bin/python benchmarks/probe_hostile.py [--quick] [--workdir DIR]

Four families, each on files the project generates (``mjcost synth``) and then damages:

- readers: C3D and BVH mutants (rates, block pointers, scales, frame counts, byte flips,
  truncations) read, resampled and turned into demonstrations, in a child process with a
  per-file alarm;
- options: every numeric option of :data:`mjcost.app.ranges.OPTION_RANGES` with hostile values
  (nan, inf, negative, 0, 1e-300, 1e300, 1e18, words) on the commands that take it;
- task files: every numeric key of :data:`mjcost.app.ranges.TASK_RANGES` with hostile values,
  through ``mjcost run --check`` (the run performs exactly these checks);
- state: output paths that are files, directories or read-only, an unwritable cache, damaged
  cache entries, a damaged plan directory.

A probe is *clean* when the command exits 0, 2 or 3 with no traceback, *traceback* when it
exits otherwise (1: an internal error) or prints one, and *hang* when it outlives its timeout.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Where the probed commands run: set PROBE_CWD (and PYTHONPATH) to probe another checkout.
CWD = Path(os.environ.get("PROBE_CWD", ROOT))
MJCOST = [sys.executable, "-m", "mjcost"]
HOSTILE = ["nan", "inf", "-inf", "-1", "0", "1e-300", "1e300", "1e18", "abc", "1e6", "2.5"]


class Tally:
    def __init__(self) -> None:
        self.rows: dict[str, list[int]] = {}
        self.bad: list[str] = []

    def add(self, family: str, outcome: str, what: str) -> None:
        row = self.rows.setdefault(family, [0, 0, 0, 0])  # tried, clean, traceback, hang
        row[0] += 1
        row[{"clean": 1, "traceback": 2, "hang": 3}[outcome]] += 1
        if outcome != "clean":
            self.bad.append(f"{family}: {outcome}: {what}")

    def table(self) -> str:
        lines = [
            "| family | tried | clean errors/results | tracebacks | hangs |",
            "|---|---|---|---|---|",
        ]
        tot = [0, 0, 0, 0]
        for fam, r in self.rows.items():
            lines.append(f"| {fam} | {r[0]} | {r[1]} | {r[2]} | {r[3]} |")
            tot = [a + b for a, b in zip(tot, r, strict=True)]
        lines.append(f"| **all** | {tot[0]} | {tot[1]} | {tot[2]} | {tot[3]} |")
        return "\n".join(lines)


def _on_recording(command: str, ntu: Path, *more: str) -> list[str]:
    """``mjcost <command>`` on one recording at a given radius (0.3 m: no learning), then ``more``."""
    return [command, "--recording", str(ntu), "--radius", "0.3", *more]


def run_cli(args: list[str], timeout: float, env: dict[str, str] | None = None) -> str:
    """'clean', 'traceback' or 'hang' for one mjcost invocation."""
    try:
        p = subprocess.run(
            [*MJCOST, *args],
            check=False,
            capture_output=True,
            text=True,
            timeout=timeout,
            env={**os.environ, **(env or {})},
            cwd=CWD,
        )
    except subprocess.TimeoutExpired:
        return "hang"
    if p.returncode not in (0, 2, 3) or "Traceback" in p.stderr:
        sys.stderr.write(
            f"  exit {p.returncode}: {' '.join(args)}\n    {p.stderr.strip()[-400:]}\n"
        )
        return "traceback"
    return "clean"


# ----------------------------------------------------------------------------- readers
_READER_CHILD = r"""
import json, signal, sys, traceback
from pathlib import Path
from irl.errors import MjcostError
from irl.data.corpus import load_recordings
from irl.data.formats import DataFormat
from irl.data.resample import resample_recording
from irl.costmap.corpus import demonstrations
import numpy as np

def alarm(*_):
    raise TimeoutError("alarm")
signal.signal(signal.SIGALRM, alarm)
for line in sys.stdin:
    item = json.loads(line)
    files = [Path(f) for f in item["files"]]
    signal.alarm(20)
    try:
        data = DataFormat(pairs=((item["files"][0], item["files"][1]),)) if len(files) == 2 else DataFormat()
        loaded = load_recordings(files[:1], data, progress=False, strict=True)
        for rec in loaded.recordings:
            at = resample_recording(rec, 30.0)
            demos, _ = demonstrations([at], ee_joint="HandRight")
            for d in demos:
                for a in (d.r_hand, d.h_hand):
                    ok = np.isfinite(a)
                    assert np.all(np.abs(a[ok]) < 1e4), "coordinates beyond any lab"
        out = "clean"
    except MjcostError:
        out = "clean"
    except TimeoutError:
        out = "hang"
    except Exception:
        out = "traceback:" + traceback.format_exc().strip().splitlines()[-1]
    finally:
        signal.alarm(0)
    print(json.dumps({"id": item["id"], "out": out}), flush=True)
"""


def c3d_mutants(good: Path, out: Path, rng_seed: int, n_flips: int) -> list[list[Path]]:
    import random
    import struct

    rnd = random.Random(rng_seed)
    base = good.read_bytes()
    muts: list[tuple[str, bytes]] = []
    param_block = base[0]
    # header words (1-based, 16-bit): 9 = data-start block, 11-12 = rate (float), 7-8 = scale
    for name, word, fmt, value in [
        ("rate_inf", 10, "<f", float("inf")),
        ("rate_1e30", 10, "<f", 1e30),
        ("rate_1e-6", 10, "<f", 1e-6),
        ("rate_nan", 10, "<f", float("nan")),
        ("rate_neg", 10, "<f", -120.0),
        ("scale_0", 6, "<f", 0.0),
        ("scale_1e30", 6, "<f", 1e30),
        ("scale_nan", 6, "<f", float("nan")),
    ]:
        b = bytearray(base)
        b[2 * word : 2 * word + 4] = struct.pack(fmt, value)
        muts.append((name, bytes(b)))
    for block in (0, 1, param_block, 0xFFFF):
        b = bytearray(base)
        b[16:18] = struct.pack("<H", block)
        muts.append((f"data_block_{block}", bytes(b)))
    for first, last in ((1, 0), (5, 1), (1, 65535)):
        b = bytearray(base)
        b[6:8], b[8:10] = struct.pack("<H", first), struct.pack("<H", last)
        muts.append((f"frames_{first}_{last}", bytes(b)))
    for frac in (0.0, 0.01, 0.3, 0.6, 0.99):
        muts.append((f"trunc_{frac}", base[: int(len(base) * frac)]))
    for k in range(n_flips):
        b = bytearray(base)
        for _ in range(rnd.choice((1, 1, 4, 32))):
            i = rnd.randrange(len(b)) if rnd.random() < 0.5 else rnd.randrange(min(len(b), 4096))
            b[i] = rnd.randrange(256)
        muts.append((f"flip_{k}", bytes(b)))
    files = []
    # Files whose header and POINT:RATE agree on a bad rate, or whose markers are far away

    from irl.data.c3d_format import read_c3d_points, write_c3d

    labels, pts, rate, units = read_c3d_points(good)
    ok = pts[..., 3] >= 0
    for name, r, scale in [
        ("both_rates_1e30", 1e30, 1.0),
        ("both_rates_1e-6", 1e-6, 1.0),
        ("both_rates_0.5", 0.5, 1.0),
        ("both_rates_2e4", 2e4, 1.0),
        ("coords_x1e30", rate, 1e30),
        ("coords_x1e6", rate, 1e6),
    ]:
        p = out / f"{good.stem}_{name}.c3d"
        write_c3d(p, labels, pts[..., :3] * scale, ok, rate=r, units=units.strip() or "mm")
        files.append([p])
    for name, data in muts:
        p = out / f"{good.stem}_{name}.c3d"
        p.write_bytes(data)
        files.append([p])
    return files


def bvh_mutants(a: Path, b: Path, out: Path, rng_seed: int, n_flips: int) -> list[list[Path]]:
    import random

    rnd = random.Random(rng_seed)
    text = a.read_text()
    lines = text.splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip() == "MOTION")
    muts: list[tuple[str, str]] = []
    for ft in ("1e-12", "1e-9", "1e300", "inf", "nan", "0", "-0.01", "abc", "1e-5"):
        m = list(lines)
        m[k + 2] = f"Frame Time: {ft}"
        muts.append((f"ft_{ft}", "\n".join(m)))
    n = int(lines[k + 1].split(":")[1])
    for frames in (0, -1, n - 5, n + 5, 10**9, "x"):
        m = list(lines)
        m[k + 1] = f"Frames: {frames}"
        muts.append((f"frames_{frames}", "\n".join(m)))
    muts.append(("extra_lines", "\n".join(lines + lines[-3:])))
    muts.append(
        (
            "nan_channels",
            "\n".join(lines[: k + 3] + [ln.replace("0.", "nan ", 1) for ln in lines[k + 3 :]]),
        )
    )
    muts.append(("huge_offsets", text.replace("OFFSET 0", "OFFSET 1e30", 3)))
    muts.append(("no_motion", "\n".join(lines[:k])))
    for frac in (0.0, 0.1, 0.5, 0.9):
        muts.append((f"trunc_{frac}", text[: int(len(text) * frac)]))
    for j in range(n_flips):
        chars = list(text)
        for _ in range(rnd.choice((1, 3, 10))):
            chars[rnd.randrange(len(chars))] = rnd.choice("0123456789.-e \n{}:abcXYZ")
        muts.append((f"flip_{j}", "".join(chars)))
    files = []
    for name, data in muts:
        p = out / f"{a.stem}__{name}.bvh"
        p.write_text(data)
        files.append([p, b])
    return files


def ntu_mutants(good: Path, out: Path, rng_seed: int, n: int) -> list[list[Path]]:
    import random

    rnd = random.Random(rng_seed)
    lines = good.read_text().splitlines()
    tokens = ["999999999", "-1", "0", "1e30", "nan", "inf", "abc", "", "2", "26", "100000"]
    files = []
    for k in range(n):
        m = list(lines)
        for _ in range(rnd.choice((1, 1, 2, 5))):
            i = rnd.randrange(len(m))
            tok = rnd.choice(tokens)
            parts = m[i].split()
            if rnd.random() < 0.5 or not parts:
                m[i] = tok
            else:
                parts[rnd.randrange(len(parts))] = tok
                m[i] = " ".join(parts)
        if rnd.random() < 0.1:
            m = m[: rnd.randrange(len(m))]
        p = out / f"{good.stem}_m{k}.skeleton"
        p.write_text("\n".join(m) + "\n")
        files.append([p])
    return files


def probe_readers(t: Tally, items: list[list[Path]], family: str) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-c", _READER_CHILD],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=CWD,
    )
    assert proc.stdin is not None and proc.stdout is not None
    for i, files in enumerate(items):
        proc.stdin.write(json.dumps({"id": i, "files": [str(f) for f in files]}) + "\n")
    proc.stdin.close()
    seen = set()
    deadline = time.monotonic() + 30 * len(items) + 60
    for line in proc.stdout:
        r = json.loads(line)
        seen.add(r["id"])
        outcome = r["out"].split(":", 1)[0]
        t.add(family, outcome, f"{items[r['id']][0].name} {r['out']}")
        if time.monotonic() > deadline:
            break
    proc.wait(timeout=60)
    for i in set(range(len(items))) - seen:
        t.add(family, "hang", items[i][0].name)  # the child died or stopped: count it


# ----------------------------------------------------------------------------- options
def probe_options(t: Tally, work: Path, ntu: Path, quick: bool) -> None:
    from mjcost.app.cli import build_parser
    from mjcost.app.ranges import OPTION_RANGES

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    base = {
        "learn": ["learn", str(ntu.parent), "--bootstrap", "0", "--quiet", "--no-cache"],
        "plan": _on_recording("plan", ntu, "--waypoints", "12"),
        "stream": _on_recording("stream", ntu),
        "synth": ["synth", "--action", "107=0.3", "--demos", "1"],
        "gridworld": ["gridworld", "--demos", "50"],
        "validate": ["validate", "--plan-dir", str(work / "plan_ok")],
        "render": ["render", "--plan-dir", str(work / "plan_ok"), "--size", "64x48"],
        "export": [
            "export",
            "--plan-dir",
            str(work / "plan_ok"),
            "--spheres",
            str(work / "s.json"),
        ],
        "run": ["run", str(work / "task.toml"), "--check"],
        "demo": ["demo", "--quick", "--no-render"],
    }
    values = HOSTILE[:6] if quick else HOSTILE
    n = 0
    for name, sp in sub.choices.items():
        if name not in base:
            continue
        for action in sp._actions:
            opt = next((o for o in action.option_strings if o in OPTION_RANGES), None)
            if opt is None or opt in ("--jobs",) and name == "demo":
                continue
            for v in values:
                nargs = action.nargs
                vals = [v] * (3 if nargs == 3 else 2 if nargs == 2 else 1)
                if opt in ("--start", "--goal-q") and name in ("plan", "stream"):
                    vals = [v] * 7
                out = work / f"opt{n}"
                n += 1
                args = [*base[name], opt, *vals]
                if name in ("plan", "stream", "gridworld", "validate", "learn", "demo"):
                    args += ["--out", str(out if name != "learn" else out / "radii.json")]
                elif name == "synth":
                    args += [str(out)]
                elif name == "render":
                    args += ["--out", str(out / "v.mp4")]
                t.add("options", run_cli(args, timeout=240), " ".join(args))


# ----------------------------------------------------------------------------- task files
def probe_tasks(t: Tally, work: Path, data_dir: Path, quick: bool) -> None:
    from mjcost.app.ranges import TASK_RANGES

    values = ["nan", "inf", "-1", "0", "1e-300", "1e300", "1e18", "-1e18", '"x"', "[1, 2]", "true"]
    if quick:
        values = values[:6]
    for i, ((sec, key), _) in enumerate(TASK_RANGES.items()):
        for j, v in enumerate(values):
            f = work / f"task_{i}_{j}.toml"
            head = f'[task]\nname = "probe"\nactions = [107]\ndata_dir = "{data_dir}"\n'
            f.write_text(head + ("" if sec == "task" else f"[{sec}]\n") + f"{key} = {v}\n")
            t.add("task files", run_cli(["run", str(f), "--check"], timeout=60), f"{sec}.{key}={v}")


# ----------------------------------------------------------------------------- state
def probe_state(t: Tally, work: Path, ntu: Path, data_dir: Path) -> None:
    afile = work / "a_file"
    afile.write_text("x")
    ro = work / "readonly"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    cases = {
        "learn --out dir": [
            "learn",
            str(data_dir),
            "--bootstrap",
            "0",
            "--quiet",
            "--out",
            str(work),
        ],
        "learn --out under file": [
            "learn",
            str(data_dir),
            "--quiet",
            "--out",
            str(afile / "r.json"),
        ],
        "plan --out file": _on_recording("plan", ntu, "--out", str(afile)),
        "stream --out file": _on_recording("stream", ntu, "--out", str(afile)),
        "stream --video dir": _on_recording(
            "stream", ntu, "--out", str(work / "st"), "--video", str(work)
        ),
        "synth into file": ["synth", "--action", "107=0.3", "--demos", "1", str(afile)],
        "run --out file": ["run", str(work / "task.toml"), "--out", str(afile)],
        "plan --out read-only": _on_recording("plan", ntu, "--out", str(ro / "p")),
        "render --out dir": ["render", "--plan-dir", str(work / "plan_ok"), "--out", str(work)],
    }
    for what, args in cases.items():
        t.add("state", run_cli(args, timeout=300), what)
    # an unwritable cache: learn and plan must still work (the cache is skipped, warned)
    env = {"MJCOST_CACHE_DIR": str(afile)}
    t.add(
        "state",
        run_cli(
            ["learn", str(data_dir), "--bootstrap", "0", "--quiet", "--out", str(work / "r1.json")],
            300,
            env,
        ),
        "cache is a file (learn)",
    )
    t.add(
        "state",
        run_cli(
            _on_recording("plan", ntu, "--waypoints", "12", "--out", str(work / "p_cache")),
            300,
            env,
        ),
        "cache is a file (plan)",
    )
    # damaged plan directory for validate / render / export
    for name, damage in {
        "npz truncated": lambda d: (d / "trajectory.npz").write_bytes(
            (d / "trajectory.npz").read_bytes()[:100]
        ),
        "npz deleted": lambda d: (d / "trajectory.npz").unlink(),
        "metrics garbage": lambda d: (d / "metrics.json").write_bytes(os.urandom(64)),
        "scenario garbage": lambda d: (d / "scenario.json").write_bytes(os.urandom(64)),
        "scenario {}": lambda d: (d / "scenario.json").write_text("{}"),
    }.items():
        d = work / f"damaged_{name.replace(' ', '_')}"
        shutil.copytree(work / "plan_ok", d)
        damage(d)
        for cmd in (
            ["validate", "--plan-dir", str(d), "--out", str(d / "v")],
            ["export", "--plan-dir", str(d), "--spheres", str(d / "s.json")],
        ):
            t.add("state", run_cli(cmd, 120), f"{cmd[0]} on {name}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer values and mutants")
    ap.add_argument("--workdir", type=Path, help="keep the probe files here")
    ap.add_argument("--only", nargs="+", choices=("readers", "options", "tasks", "state"))
    a = ap.parse_args()
    work = a.workdir or Path(tempfile.mkdtemp(prefix="mjcost-probe-"))
    work.mkdir(parents=True, exist_ok=True)
    os.environ["MJCOST_CACHE_DIR"] = str(work / "cache")
    os.environ.setdefault("MUJOCO_GL", "egl")
    t = Tally()
    only = set(a.only or ("readers", "options", "tasks", "state"))
    t0 = time.perf_counter()
    for fmt in ("ntu", "c3d", "bvh"):
        if not (work / fmt).exists():
            subprocess.run(
                [
                    *MJCOST,
                    "synth",
                    "--action",
                    "107=0.3",
                    "--demos",
                    "2",
                    "--format",
                    fmt,
                    str(work / fmt),
                ],
                check=True,
                capture_output=True,
                cwd=CWD,
            )
    ntu = sorted((work / "ntu").rglob("*.skeleton"))[0]
    if not (work / "plan_ok").exists():
        subprocess.run(
            [
                *MJCOST,
                *_on_recording("plan", ntu, "--waypoints", "12", "--out", str(work / "plan_ok")),
            ],
            check=False,
            capture_output=True,
            cwd=CWD,
        )
    (work / "task.toml").write_text(
        f'[task]\nname = "probe"\nactions = [107]\ndata_dir = "{work / "ntu"}"\n[planner]\nrecordings = 1\nwaypoints = 12\n[render]\nenabled = false\n'
    )
    n_flips = 20 if a.quick else 120
    if "readers" in only:
        mut = work / "mutants"
        mut.mkdir(exist_ok=True)
        c3d = sorted((work / "c3d").rglob("*.c3d"))[0]
        probe_readers(t, c3d_mutants(c3d, mut, 1, n_flips), "C3D reader")
        p1 = sorted((work / "bvh").rglob("*_p1.bvh"))[0]
        p2 = p1.with_name(p1.name.replace("_p1", "_p2"))
        probe_readers(t, bvh_mutants(p1, p2, mut, 2, n_flips), "BVH reader")
        ntu_dir = work / "mutants_ntu"  # own folder: the NTU names would collide
        ntu_dir.mkdir(exist_ok=True)
        probe_readers(t, ntu_mutants(ntu, ntu_dir, 3, n_flips + 20), "NTU reader")
    if "tasks" in only:
        probe_tasks(t, work, work / "ntu", a.quick)
    if "options" in only:
        probe_options(t, work, ntu, a.quick)
    if "state" in only:
        probe_state(t, work, ntu, work / "ntu")
    print(t.table())
    print(f"\n{time.perf_counter() - t0:.0f} s; work dir {work}")
    for b in t.bad:
        print(" ", b)
    return 0 if not t.bad else 1


if __name__ == "__main__":
    sys.exit(main())

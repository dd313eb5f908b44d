"""Benchmark: NTU .skeleton parse throughput of irl.data.ntu against a line-by-line reader.

The baseline is a straightforward reader in the style of st-gcn's
``tools/utils/ntu_read_skeleton.py`` (Python loops, ``float()`` per value, a dict per body and
per joint), timed in the same run on the same synthetic files, with the same repeats. Two
corpora: the synthetic corpus of ``mjcost synth`` (2-3 bodies, 40-120 frames, ~440 KB per file)
and files of real NTU size (../shared/reference/mocap-data.md §8: 2 bodies, 52-70 frames,
~300 KB), where per-file costs weigh more. irl.data.ntu is timed with its numba token scanner (the
default) and with the numpy one. Also times :func:`irl.data.corpus.load_corpus` with two worker
processes (cold cache) and from a warm cache.

Run: ``.venv/bin/python benchmarks/bench_ingest.py [--files 40] [--repeat 5]``. Target: the
parser is at least 5x faster than the baseline on both corpora.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from irl.data import _ntu_fast
from irl.data.corpus import load_corpus
from irl.data.ntu import read_skeleton, write_skeleton
from irl.data.synth import synth_recording, write_synthetic_corpus


def baseline_read_skeleton(file: str | Path) -> dict:
    """st-gcn-style reader: one dict per frame, body and joint, float() per value."""
    with open(file) as f:
        skeleton_sequence: dict = {"numFrame": int(f.readline()), "frameInfo": []}
        for _t in range(skeleton_sequence["numFrame"]):
            frame_info: dict = {"numBody": int(f.readline()), "bodyInfo": []}
            for _m in range(frame_info["numBody"]):
                body_info_key = [
                    "bodyID", "clipedEdges", "handLeftConfidence", "handLeftState",
                    "handRightConfidence", "handRightState", "isResticted", "leanX", "leanY",
                    "trackingState",
                ]  # fmt: skip
                body_info = {
                    k: float(v) for k, v in zip(body_info_key, f.readline().split(), strict=False)
                }
                body_info["numJoint"] = int(f.readline())
                body_info["jointInfo"] = []
                for _v in range(body_info["numJoint"]):
                    joint_info_key = [
                        "x", "y", "z", "depthX", "depthY", "colorX", "colorY", "orientationW",
                        "orientationX", "orientationY", "orientationZ", "trackingState",
                    ]  # fmt: skip
                    joint_info = {
                        k: float(v)
                        for k, v in zip(joint_info_key, f.readline().split(), strict=False)
                    }
                    body_info["jointInfo"].append(joint_info)
                frame_info["bodyInfo"].append(body_info)
            skeleton_sequence["frameInfo"].append(frame_info)
    return skeleton_sequence


def baseline_read_xyz(file: str | Path, max_body: int = 2, num_joint: int = 25) -> np.ndarray:
    """st-gcn's read_xyz on top of the baseline reader: (3, T, 25, M) array, first M bodies."""
    seq_info = baseline_read_skeleton(file)
    data = np.zeros((3, seq_info["numFrame"], num_joint, max_body))
    for n, f in enumerate(seq_info["frameInfo"]):
        for m, b in enumerate(f["bodyInfo"]):
            for j, v in enumerate(b["jointInfo"]):
                if m < max_body and j < num_joint:
                    data[:, n, j, m] = [v["x"], v["y"], v["z"]]
    return data


def _best_interleaved(fns: list, files: list[Path], repeat: int) -> list[float]:
    """Best-of-``repeat`` wall time of each reader over all files, alternating the readers
    within each round so that load from other processes affects them alike."""
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            for f in files:
                fn(f)
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def _ntu_size_corpus(out: Path, n_files: int, rng: np.random.Generator) -> list[Path]:
    """Files of real NTU size: 2 bodies in every frame, 52-70 frames (~300 KB each)."""
    out.mkdir(parents=True)
    files = []
    for i in range(n_files):
        rec = synth_recording(0.3, rng, action=58, n_frames=int(rng.integers(52, 71)), p_spurious=0.0)  # fmt: skip
        files.append(write_skeleton(out / f"S001C001P{i + 1:03d}R001A058.skeleton", rec))
    return files


def _read_numpy_scan(file: Path):
    """read_skeleton with the numpy token scanner instead of the numba kernel."""
    use, _ntu_fast._USE_KERNEL = _ntu_fast._USE_KERNEL, False
    try:
        return read_skeleton(file)
    finally:
        _ntu_fast._USE_KERNEL = use


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        files = write_synthetic_corpus(
            tmp_path / "corpus", {107: 0.5, 113: 0.2}, n_demos=max(1, args.files // 2),
            rng=np.random.default_rng(0),
        )  # fmt: skip
        mb = sum(f.stat().st_size for f in files) / 1e6
        for f in files:  # warm the OS page cache so both readers see the same I/O
            f.read_bytes()
        # Sanity: both readers agree on the coordinates of the first-listed body per frame.
        rec, ref = read_skeleton(files[0]), baseline_read_xyz(files[0])
        for n in range(rec.n_frames):
            (b,) = (
                np.flatnonzero(rec.extra["body_slot"][n] == 0) if rec.present[n].any() else (None,)
            )
            if b is not None:
                assert np.allclose(rec.xyz[n, b], ref[:, n, :, 0].T), "readers disagree"

        small = _ntu_size_corpus(tmp_path / "ntu_size", args.files, np.random.default_rng(1))
        for f in small:
            f.read_bytes()
        read_skeleton(small[0])  # compile (or load) the numba scanner outside the timing
        readers = [read_skeleton, _read_numpy_scan, baseline_read_skeleton, baseline_read_xyz]
        for label, group in (
            ("synthetic corpus, 2-3 bodies, 40-120 frames, CRLF", files),
            ("real NTU size, 2 bodies, 52-70 frames, CRLF", small),
        ):
            size = sum(f.stat().st_size for f in group) / 1e6
            t_fast, t_np, t_base, t_base_xyz = _best_interleaved(readers, group, args.repeat)
            n = len(group)
            print(f"{label}: {n} files, {size:.1f} MB ({size * 1e3 / n:.0f} KB/file), best of {args.repeat}")  # fmt: skip
            print(f"  irl.data.ntu.read_skeleton          {size / t_fast:7.1f} MB/s  ({t_fast * 1e3 / n:6.2f} ms/file)")  # fmt: skip
            print(f"  irl.data.ntu, numpy token scan      {size / t_np:7.1f} MB/s  ({t_np * 1e3 / n:6.2f} ms/file)")  # fmt: skip
            print(f"  baseline read_skeleton (dicts) {size / t_base:7.1f} MB/s  ({t_base * 1e3 / n:6.2f} ms/file)")  # fmt: skip
            print(f"  baseline read_xyz (+ array)    {size / t_base_xyz:7.1f} MB/s")
            print(f"  speed-up vs read_skeleton: {t_base / t_fast:.1f}x   vs read_xyz: {t_base_xyz / t_fast:.1f}x   (target >= 5x); numpy scan: {t_base / t_np:.1f}x")  # fmt: skip

        cache = tmp_path / "cache"
        t0 = time.perf_counter()
        res = load_corpus(tmp_path / "corpus", jobs=2, cache_dir=cache, progress=False)
        t_cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        res2 = load_corpus(tmp_path / "corpus", jobs=1, cache_dir=cache, progress=False)
        t_warm1 = time.perf_counter() - t0
        t0 = time.perf_counter()
        load_corpus(tmp_path / "corpus", jobs=2, cache_dir=cache, progress=False)
        t_warm2 = time.perf_counter() - t0
        assert len(res.recordings) == len(res2.recordings) == len(files) and not res.skipped
        print(f"load_corpus jobs=2, cold cache {mb / t_cold:7.1f} MB/s  ({t_cold:.2f} s)")
        print(f"load_corpus jobs=1, warm cache {mb / t_warm1:7.1f} MB/s  ({t_warm1:.2f} s)")
        print(f"load_corpus jobs=2, warm cache {mb / t_warm2:7.1f} MB/s  ({t_warm2:.2f} s)")


if __name__ == "__main__":
    main()

"""The ``rotations`` command line on 1,000,000 rows: a CSV file and the same rows as ``.npy``, to Euler angles.

Each run is the whole command (start-up, reading, the requests in chunks, writing the output), as a user
runs it, against ``python -m service`` with one worker. Best of ``--repeat``.

Run: ``python benchmarks/bench_cli.py [--n 1000000] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

from reliability_support import ServerProcess

TO_EULER = ["--from", "quaternion", "--order", "xyzw", "--to", "euler", "--sequence", "ZYX", "--frame", "intrinsic"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    q = np.random.default_rng(5).normal(size=(args.n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    script = Path(sys.executable).with_name("rotations")
    with tempfile.TemporaryDirectory() as folder, ServerProcess() as server:
        work = Path(folder)
        np.save(work / "q.npy", q)
        np.savetxt(work / "q.csv", q, delimiter=",", fmt="%.17g", header="x,y,z,w", comments="")
        print(f"rotations convert, {args.n:,} quaternions to Euler angles (best of {args.repeat})")
        for source, target in (("q.csv", "e.csv"), ("q.npy", "e.npy")):
            times = []
            for _ in range(args.repeat):
                start = time.perf_counter()
                command = [str(script), "convert", source, target, *TO_EULER, "--server", server.base_url]
                subprocess.run(command, cwd=work, check=True)
                times.append(time.perf_counter() - start)
            size = (work / source).stat().st_size / 2**20
            rate = args.n / min(times) / 1e6
            print(f"  {source} ({size:.0f} MiB) -> {target}: {min(times):.2f} s ({rate:.2f} M rows/s)")


if __name__ == "__main__":
    main()

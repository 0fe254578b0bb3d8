"""The sha256 of each plan's design, to check that a change leaves plans bit-identical.

    python benchmarks/plan_digests.py [MISSION ...] > digests.txt   # before the change
    python benchmarks/plan_digests.py [MISSION ...] | diff digests.txt -   # after it

Plans every mission (default: satellite mission 1 and every mission of specs/benchmarks/)
with its default settings and seed 0, in this process, and prints one line per mission:
the digest of the design's arrays (names, shapes and float64 bytes), the status and the
worst-case robustness.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def digest(theta: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(theta):
        value = np.ascontiguousarray(np.asarray(theta[key], np.float64))
        h.update(key.encode() + str(value.shape).encode() + value.tobytes())
    return h.hexdigest()[:16]


def main(argv: list[str]) -> int:
    import stlcg_cli as sp
    from stlcg_cli.jaxsetup import init_jax

    init_jax(x64=True)
    paths = [Path(a) for a in argv] or [ROOT / "specs" / "satellite-mission-1.yaml",
                                        *sorted((ROOT / "specs" / "benchmarks").glob("*.yaml"))]
    for path in paths:
        mission = sp.load_mission(path)
        result = sp.plan(mission, sp.settings_for(mission), seed=0)
        print(f"{path.name}: {digest(result.theta)} {result.status} {result.worst.rho:.12g}",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

"""End-to-end benchmarks of the aerodynamic core against baselines measured in the same run.

    python benchmarks/run.py [--quick] [--json FILE]

Figures (JSON keys):
- ``kernel_interactions_per_s_1thread`` / ``_2threads``: the Rust regularised Biot–Savart kernel, segment–point
  interactions per second, on random segments as in the C reference, with the C reference's law (Scully core,
  eps^2 = r_c^2); ``..._vatistas2`` the same for the solver's default core (one more square root per interaction).
- ``c_reference_interactions_per_s_1thread`` / ``_2threads`` and ``kernel_ratio_vs_c_reference``: the same kernel
  written in C (``benchmarks/reference/biot_savart_limit.c``, compiled here with gcc -O3 -march=native -ffast-math
  -fopenmp)
  and Rust/C at 2 threads (target >= 0.6); ``kernel_ratio_vs_c_reference_vatistas2`` Rust's default core over C.
- ``step_speedup_vs_numpy``: one full UVLM step of a flapping wing pair with a wake, Rust over the straightforward
  numpy implementation in ``benchmarks/numpy_uvlm.py`` (target >= 20).
- ``step_time_growth_bounded_wake``: step time at the end of a long run over the step time once the wake bound is
  reached (target < 1.1); ``step_time_growth_unbounded_wake`` the same without the bound.

The machine is shared and noisy: each figure is the best of several repetitions, and ratios are formed from
figures measured in this run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

C_REFERENCE = HERE / "reference" / "biot_savart_limit.c"


def best_of(fn, reps: int) -> float:
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def random_segments(n_points: int, n_segments: int, seed: int = 1):
    """Random targets in the unit cube and short segments, as in the C reference."""
    rng = np.random.default_rng(seed)
    pts = rng.random((n_points, 3))
    a = rng.random((n_segments, 3))
    b = a + np.array([0.01, 0.02, -0.01])
    return pts, a, b, np.ones(n_segments)


def bench_rust_kernel(n_points: int, n_segments: int, reps: int) -> dict[str, float]:
    from fwmav import _core

    pts, a, b, g = random_segments(n_points, n_segments)
    out = {}
    # "scully" is the C reference's law (eps^2 = r_c^2 = 1e-10); "vatistas2", the solver's default, adds a third
    # square root per interaction and is reported on its own.
    for core, suffix in (("scully", ""), ("vatistas2", "_vatistas2")):
        for threads in (1, 2):
            t = best_of(
                lambda th=threads, c=core: _core.biot_savart_velocities(pts, a, b, g, 1e-5, core=c, threads=th), reps
            )
            key = f"kernel_interactions_per_s_{threads}thread" + ("s" if threads > 1 else "") + suffix
            out[key] = n_points * n_segments / t
    return out


def bench_c_reference(n_points: int, n_segments: int, reps: int, source: Path) -> dict[str, float]:
    if not source.exists():
        raise SystemExit(f"C reference not found at {source} (pass --c-reference PATH)")
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        raise SystemExit("no C compiler (gcc) found to build the C reference")
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "bsl"
        cmd = [gcc, "-O3", "-march=native", "-ffast-math", "-fopenmp", str(source), "-o", str(exe), "-lm"]
        subprocess.run(cmd, check=True)
        for threads in (1, 2):
            env = dict(os.environ, OMP_NUM_THREADS=str(threads))
            res = subprocess.run(
                [str(exe), str(n_points), str(n_segments), str(reps)],
                env=env,
                check=True,
                capture_output=True,
                text=True,
            )
            m = re.search(r"interactions/s=([0-9.eE+-]+)", res.stdout)
            if not m:
                raise SystemExit(f"unexpected C reference output: {res.stdout!r}")
            out[f"c_reference_interactions_per_s_{threads}thread" + ("s" if threads > 1 else "")] = float(m.group(1))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller problems, fewer repetitions (under 2 minutes)")
    ap.add_argument("--json", type=Path, help="write the figures to this JSON file")
    ap.add_argument("--c-reference", type=Path, default=C_REFERENCE, help="path of biot_savart_limit.c")
    args = ap.parse_args(argv)

    n_p, n_s, reps = (2000, 4000, 3) if args.quick else (4000, 8000, 8)
    results: dict[str, object] = {
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cpus, {platform.python_version()}",
        "quick": args.quick,
    }
    results.update(bench_rust_kernel(n_p, n_s, reps))
    results.update(bench_c_reference(n_p, n_s, reps, args.c_reference))
    results["kernel_ratio_vs_c_reference"] = (
        results["kernel_interactions_per_s_2threads"] / results["c_reference_interactions_per_s_2threads"]
    )
    results["kernel_ratio_vs_c_reference_1thread"] = (
        results["kernel_interactions_per_s_1thread"] / results["c_reference_interactions_per_s_1thread"]
    )
    results["kernel_ratio_vs_c_reference_vatistas2"] = (
        results["kernel_interactions_per_s_2threads_vatistas2"] / results["c_reference_interactions_per_s_2threads"]
    )
    try:
        import step_bench
    except ImportError:
        step_bench = None
    if step_bench is not None:
        results.update(step_bench.run(quick=args.quick))

    width = max(len(k) for k in results)
    print(f"fwmav benchmarks on {results['machine']}")
    for k, v in results.items():
        print(f"  {k:{width}s}  {v:.4g}" if isinstance(v, float) else f"  {k:{width}s}  {v}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of the hover trim: wall time and simulated wingbeats per aerodynamic model, and for the UVLM model the
quasi-steady seed (parameters and Jacobian of a quasi-steady trim) against a cold start.

Usage::

    python3 benchmarks/trim_bench.py                       # quasi-steady, then uvlm cold and seeded
    python3 benchmarks/trim_bench.py --models quasi-steady --json out.json

Each row is one ``fwmav.trim.trim(speed=0)`` call; the UVLM rows stop at the tethered stage (``periodic='estimate'``,
the UVLM default) and count the wingbeats of the seed inside the seeded row. The target of issue 5: the seed cuts the
UVLM trim's wingbeats by at least half against a cold start (ratio printed). Run time: about 5 s for the
quasi-steady row; the UVLM rows take minutes (3 s per UVLM wingbeat at 30 steps on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))


def machine() -> str:
    return (
        f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cpus, Python {platform.python_version()}"
    )


def one(model: str, seed: str, steps: int, wingbeats_per_run: int | None, max_iterations: int) -> dict:
    from fwmav.trim import TrimSettings, trim

    settings = TrimSettings(
        steps_per_wingbeat=steps, wingbeats_per_run=wingbeats_per_run, max_iterations=max_iterations
    )
    t0 = time.perf_counter()
    try:
        r = trim(speed=0.0, model=model, seed=seed, settings=settings)
    except Exception as exc:  # a model that is not ready is a row that says so
        return {
            "model": model,
            "seed": seed,
            "error": f"{type(exc).__name__}: {exc}",
            "wall_time_s": time.perf_counter() - t0,
        }
    return {
        "model": model,
        "seed": seed,
        "converged": r.converged,
        "failure": r.failure,
        "wall_time_s": r.wall_time_s,
        "runs": r.runs,
        "wingbeats": r.wingbeats_simulated,
        "model_wingbeats": r.wingbeats_simulated - r.seed_wingbeats,
        "seed_wingbeats": r.seed_wingbeats,
        "frequency_hz": r.frequency_hz,
        "body_pitch_deg": r.body_pitch_deg,
        "power_w": r.power_w,
        "stage": r.stage,
        "steps_per_wingbeat": steps,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", default="quasi-steady,uvlm", help="comma-separated (default quasi-steady,uvlm)")
    ap.add_argument("--qs-steps", type=int, default=60, help="steps per wingbeat, quasi-steady (default 60)")
    ap.add_argument("--uvlm-steps", type=int, default=30, help="steps per wingbeat, uvlm (default 30)")
    ap.add_argument("--uvlm-wingbeats-per-run", type=int, default=4, help="tethered wingbeats per UVLM run")
    ap.add_argument("--max-iterations", type=int, default=15)
    ap.add_argument("--json", metavar="FILE", help="write the rows as JSON")
    args = ap.parse_args(argv)
    rows = []
    for model in [m.strip() for m in args.models.split(",") if m.strip()]:
        if model == "quasi-steady":
            rows.append(one(model, "cold", args.qs_steps, None, args.max_iterations))
        else:
            for seed in ("cold", "quasi-steady"):
                rows.append(one(model, seed, args.uvlm_steps, args.uvlm_wingbeats_per_run, args.max_iterations))
        for r in rows[-2:]:
            print(json.dumps(r), file=sys.stderr, flush=True)
    print(f"hover trim benchmark on {machine()}")
    print(
        f"{'model':14s} {'seed':14s} {'conv':>5s} {'wall s':>9s} {'runs':>5s} {'wingbeats':>10s} {'(model)':>8s} "
        f"{'f Hz':>8s} {'pitch deg':>10s} {'P mW':>8s}"
    )
    for r in rows:
        if "error" in r:
            print(f"{r['model']:14s} {r['seed']:14s} ERROR after {r['wall_time_s']:.1f} s: {r['error'][:150]}")
            continue
        print(
            f"{r['model']:14s} {r['seed']:14s} {str(r['converged']):>5s} {r['wall_time_s']:9.2f} {r['runs']:5d} "
            f"{r['wingbeats']:10d} {r['model_wingbeats']:8d} {r['frequency_hz']:8.3f} {r['body_pitch_deg']:10.3f} "
            f"{r['power_w'] * 1e3:8.2f}"
        )
    cold = next((r for r in rows if r["model"] == "uvlm" and r["seed"] == "cold" and "error" not in r), None)
    warm = next((r for r in rows if r["model"] == "uvlm" and r["seed"] == "quasi-steady" and "error" not in r), None)
    summary = {"machine": machine(), "rows": rows}
    if cold and warm:
        # UVLM wingbeats only (the seeded row's total also holds the cheap quasi-steady seed's)
        ratio = warm["model_wingbeats"] / cold["model_wingbeats"]
        summary["uvlm_wingbeats_seeded_over_cold"] = ratio
        print(
            f"uvlm wingbeats, quasi-steady seed / cold start: {warm['model_wingbeats']} / {cold['model_wingbeats']} = "
            f"{ratio:.2f} (target <= 0.5); wall time ratio {warm['wall_time_s'] / cold['wall_time_s']:.2f}"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

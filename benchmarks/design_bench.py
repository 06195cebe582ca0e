"""Wall time of the whole ``fwmav design`` pipeline at each fidelity, its speed-up from 1 to 2 workers, and the
convergence of the EPA with the time step.

    python benchmarks/design_bench.py [--model quasi-steady|uvlm ...] [--workers 1,2] [--steps-per-wingbeat N]
                                      [--grid full|small] [--no-convergence] [--json FILE]

For each model and worker count it runs :func:`fwmav.design.run_design` on the built-in hawkmoth into a fresh
temporary folder (hover trim, 3 m/s cruise trim, hover control design, the 7 x 4 EPA grid, the designed climb,
figures) and reports the wall time, the speed-up over one worker and the designed point. The convergence check
re-flies the paper's point (df = 4 Hz, theta_cmd = 0.2 rad) at the chosen steps per wingbeat and at 1.5x and 2.5x
as many, and reports the EPA change (the design uses the coarse value for every grid point).

Target (issue 6): quasi-steady design under 60 s, UVLM design under 30 min, on this 2-core machine. The machine is
shared and noisy: the figures are single runs, and the load average at the start is printed with them. The UVLM
model is benchmarked only when asked for (``--model uvlm``) and importable; ``--grid small`` (2 x 2) keeps it
affordable.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))


def machine() -> dict[str, object]:
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


def design_once(model: str, workers: int, steps: int, grid: str) -> dict[str, object]:
    from fwmav.climb import ClimbSettings
    from fwmav.design import run_design

    df = None if grid == "full" else np.array([2.0, 4.0])
    th = None if grid == "full" else np.array([0.2, 0.4])
    with tempfile.TemporaryDirectory(prefix="fwmav-design-bench-") as d:
        t0 = time.perf_counter()
        res = run_design(
            d,
            model=model,
            workers=workers,
            progress=False,
            df_values=df,
            theta_values=th,
            settings=ClimbSettings(steps_per_wingbeat=steps),
        )
        wall = time.perf_counter() - t0
    p = res.designed
    return {
        "model": model,
        "workers": workers,
        "grid": grid,
        "points": len(res.points),
        "steps_per_wingbeat": steps,
        "wall_s": wall,
        "timings_s": res.timings,
        "feasible": sum(1 for q in res.points if q.feasible),
        "steady": sum(1 for q in res.points if q.epa_j_per_m is not None),
        "designed": None
        if p is None
        else {
            "df_hz": p.df_hz,
            "theta_cmd_rad": p.theta_cmd_rad,
            "epa_j_per_m": p.epa_j_per_m,
            "climb_rate_m_s": p.climb_rate_m_s,
            "power_w": p.power_w,
        },
    }


def convergence(model: str, steps: int) -> list[dict[str, object]]:
    from fwmav.climb import ClimbSettings, climb
    from fwmav.trim import TrimSettings, trim

    out = []
    for n in (steps, int(round(1.5 * steps)), int(round(2.5 * steps))):
        hv = trim(speed=0.0, model=model, settings=TrimSettings(steps_per_wingbeat=n))
        t0 = time.perf_counter()
        r = climb(hv, 4.0, 0.2, settings=ClimbSettings(steps_per_wingbeat=n), keep_history=False)
        out.append(
            {
                "steps_per_wingbeat": n,
                "epa_j_per_m": r.epa_j_per_m,
                "climb_rate_m_s": r.climb_rate_m_s,
                "power_w": r.power_w,
                "hover_frequency_hz": hv.frequency_hz,
                "failure": r.failure,
                "wall_s": time.perf_counter() - t0,
            }
        )
    ref = out[-1]["epa_j_per_m"]
    for row in out:
        e = row["epa_j_per_m"]
        row["epa_change_vs_finest"] = None if (e is None or ref is None) else e / ref - 1.0
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", action="append", default=None, help="quasi-steady (default) and/or uvlm")
    ap.add_argument("--workers", default="1,2", help="worker counts, comma separated (default 1,2)")
    ap.add_argument("--steps-per-wingbeat", type=int, default=None, help="default: the ClimbSettings default")
    ap.add_argument("--grid", choices=["full", "small"], default="full", help="7x4 (default) or 2x2")
    ap.add_argument("--no-convergence", action="store_true", help="skip the EPA time-step convergence check")
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    args = ap.parse_args(argv)
    from fwmav.climb import ClimbSettings

    steps = args.steps_per_wingbeat or ClimbSettings().steps_per_wingbeat
    models = args.model or ["quasi-steady"]
    workers = [int(w) for w in args.workers.split(",")]
    info = {"machine": machine(), "runs": [], "convergence": {}}
    for model in models:
        if model == "uvlm":
            try:
                from fwmav.aero import make_model
                from fwmav.vehicle import hawkmoth

                make_model("uvlm", hawkmoth())
            except Exception as exc:  # noqa: BLE001 - report and skip an unavailable model
                print(f"uvlm model unavailable ({exc}); skipped", file=sys.stderr)
                continue
        for w in workers:
            print(f"design: {model}, {w} worker(s), {args.grid} grid, {steps} steps/wingbeat ...", file=sys.stderr)
            info["runs"].append(design_once(model, w, steps, args.grid))
        if not args.no_convergence:
            info["convergence"][model] = convergence(model, steps)
    base = {r["model"]: r["wall_s"] for r in info["runs"] if r["workers"] == min(workers)}
    print(
        f"machine: {info['machine']['platform']}, {info['machine']['cpus']} CPUs, load average at start "
        f"{info['machine']['load_average']}"
    )
    print(
        f"{'model':14s} {'grid':6s} {'workers':>7s} {'wall [s]':>9s} {'speed-up':>9s} {'steady':>7s} "
        f"{'feasible':>8s}  designed point"
    )
    for r in info["runs"]:
        r["speedup"] = base[r["model"]] / r["wall_s"]
        d = r["designed"]
        dtxt = (
            "none"
            if d is None
            else (f"df {d['df_hz']:g} Hz, theta {d['theta_cmd_rad']:.2f} rad, EPA {d['epa_j_per_m'] * 1e3:.2f} mJ/m")
        )
        print(
            f"{r['model']:14s} {r['grid']:6s} {r['workers']:7d} {r['wall_s']:9.1f} {r['speedup']:9.2f} "
            f"{r['steady']:4d}/{r['points']:<2d} {r['feasible']:8d}  {dtxt}"
        )
    for model, rows in info["convergence"].items():
        print(f"EPA convergence with the time step ({model}, df 4 Hz, theta 0.2 rad):")
        for row in rows:
            e = row["epa_j_per_m"]
            ch = row["epa_change_vs_finest"]
            print(
                f"  {row['steps_per_wingbeat']:3d} steps/wingbeat: EPA "
                + ("-" if e is None else f"{e * 1e3:.3f} mJ/m")
                + ("" if ch is None else f" ({ch:+.2%} vs the finest)")
                + f", {row['wall_s']:.1f} s"
            )
    if args.json:
        Path(args.json).write_text(json.dumps(info, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())

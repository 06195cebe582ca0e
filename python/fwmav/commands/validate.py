"""``fwmav validate``: run every shipped validation case and report reference, computed, error, tolerance."""

from __future__ import annotations

import argparse
import json
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="run the validation cases (analytic solutions, conservation laws, convergence orders)",
        description="Run the shipped validation cases. Exit code 1 when any case fails.",
    )
    p.add_argument("cases", nargs="*", help="case-name prefixes to run (default: all), e.g. lift_slope wagner")
    p.add_argument("--quick", action="store_true", help="coarse versions of every case (under a minute per group)")
    p.add_argument("--json", action="store_true", help="print a JSON list of result objects instead of a table")
    p.add_argument("--list", action="store_true", help="list the cases and exit")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fwmav import validation

    cases = validation.select(args.cases)
    if args.list:
        for c in cases:
            print(f"{c.name:40s} {c.description}")
        return 0
    rows: list[dict[str, object]] = []
    all_passed = True
    if not args.json:
        print(f"{'case':34s} {'quantity':52s} {'reference':>12s} {'computed':>12s} {'error':>10s} {'tol':>9s}  ok")
    for c in cases:
        r = validation.run(c, quick=args.quick)
        all_passed &= r.passed
        if r.failure:
            rows.append(
                dict(
                    case=c.name,
                    quantity="(case failed to run)",
                    reference=None,
                    computed=None,
                    error=None,
                    tolerance=None,
                    passed=False,
                    note=r.failure,
                )
            )
            if not args.json:
                print(f"{c.name:34s} FAILED TO RUN: {r.failure}")
            continue
        for res in r.results:
            rows.append(res.as_dict())
            if not args.json:
                mark = "pass" if res.passed else "FAIL"
                print(
                    f"{res.case:34s} {res.quantity[:52]:52s} {res.reference:12.5g} {res.computed:12.5g} "
                    f"{res.error:10.3g} {res.tolerance:9.3g}  {mark}"
                )
        if not args.json:
            print(f"{'':34s} ({r.seconds:.1f} s)", file=sys.stderr)
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        n_fail = sum(1 for row in rows if not row["passed"])
        print(f"{len(rows) - n_fail} passed, {n_fail} failed")
    return 0 if all_passed else 1

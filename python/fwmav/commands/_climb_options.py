"""Command-line options shared by ``fwmav climb``, ``fwmav grid`` and ``fwmav design`` (declared once here)."""

from __future__ import annotations

import argparse


def add_climb_arguments(p: argparse.ArgumentParser, *, per_climb: bool) -> None:
    """--vehicle, --model, --wingbeats, --steps-per-wingbeat and --law, as every climb-running command takes them.

    ``per_climb`` words the wingbeat limit for commands that run many climbs."""
    p.add_argument("--vehicle", metavar="TOML", help="vehicle file (default: the built-in hawkmoth)")
    p.add_argument("--model", default="quasi-steady", choices=["quasi-steady", "uvlm"], help="aerodynamic model")
    per = " per climb" if per_climb else ""
    p.add_argument("--wingbeats", type=int, default=None, help=f"largest number of wingbeats{per} (default 150)")
    p.add_argument("--steps-per-wingbeat", type=int, default=None, help="time steps per wingbeat (default 24)")
    p.add_argument(
        "--law",
        default="lqi",
        choices=["lqi", "pid"],
        help="pitch control law: 'lqi' (gain schedule along the trimmed climb, default) or 'pid' (paper "
        "Eq. 10 with the hover gains)",
    )

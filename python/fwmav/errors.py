"""The one exception hierarchy of fwmav.

Every error raised on purpose by fwmav, whether from Python or from the Rust core, is a :class:`FwmavError`.
Messages name the field, the value received and what was expected.

- :class:`ConfigError`: malformed user input (vehicle files, options, array shapes, NaN, out-of-range values).
- :class:`GeometryError`: degenerate meshes (zero-area or inverted panels, open bodies).
- :class:`SolverError`: a numerical failure (singular system, divergence, non-finite results).
"""

from __future__ import annotations


class FwmavError(Exception):
    """Base class of all fwmav errors."""


class ConfigError(FwmavError, ValueError):
    """Invalid input: the message names the field, the value and what was expected."""


class GeometryError(FwmavError, ValueError):
    """A mesh or geometric input is degenerate."""


class SolverError(FwmavError, RuntimeError):
    """A numerical solve or a simulation failed (singular system, divergence, non-finite values)."""


def invalid(field: str, value: object, expected: str) -> ConfigError:
    """Build a :class:`ConfigError` with the standard message form."""
    return ConfigError(f"invalid {field}: got {value!r}, expected {expected}")


__all__ = ["FwmavError", "ConfigError", "GeometryError", "SolverError", "invalid"]

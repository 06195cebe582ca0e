"""Aerodynamic models behind one interface (:mod:`fwmav.aero.base`), chosen by name with :func:`make_model`.

- ``quasi-steady``: blade-element model (translational and rotational circulation, added mass), pure Python.
- ``uvlm``: unsteady vortex-lattice wings + panel body on the Rust core (:mod:`fwmav.aero.uvlm`, imported lazily).
- ``none``: zero loads (inertial-only runs).
"""

from __future__ import annotations

from typing import Any

from fwmav.aero.base import SURFACES, AeroLoads, AeroModel, BodyMotion, NoAero, SurfaceMesh, WingMotion
from fwmav.errors import invalid

MODEL_NAMES = ("quasi-steady", "uvlm", "none")


def make_model(name: str, vehicle: Any, **options: Any) -> AeroModel:
    """Construct the model ``name`` with ``options`` and reset it for ``vehicle``."""
    if name == "quasi-steady":
        from fwmav.aero.quasi_steady import QuasiSteadyModel

        model: AeroModel = QuasiSteadyModel(**options)
    elif name == "uvlm":
        try:
            from fwmav.aero import uvlm  # written with the Rust core; imported only when asked for
        except ImportError as exc:
            raise invalid(
                "aerodynamic model", name, f"an available model (importing fwmav.aero.uvlm failed: {exc})"
            ) from exc
        model = uvlm.UVLMModel(**options)
    elif name == "none":
        if options:
            raise invalid("aero options", options, "no options for model 'none'")
        model = NoAero()
    else:
        raise invalid("aerodynamic model", name, f"one of {', '.join(MODEL_NAMES)}")
    model.reset(vehicle)
    return model


__all__ = [
    "MODEL_NAMES",
    "make_model",
    "SURFACES",
    "AeroLoads",
    "AeroModel",
    "BodyMotion",
    "NoAero",
    "SurfaceMesh",
    "WingMotion",
]

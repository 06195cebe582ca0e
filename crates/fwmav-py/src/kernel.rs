//! Direct access to the Biot–Savart kernel, for benchmarks and tests.

use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use uvlm_core::biot_savart::{self, Segments, VortexCore};

use crate::convert::{floats, to_array2, vec3s};
use crate::errors::config_error;

/// Parse a vortex-core model name.
pub fn parse_core(name: &str) -> PyResult<VortexCore> {
    match name {
        "vatistas2" => Ok(VortexCore::Vatistas2),
        "scully" => Ok(VortexCore::Scully),
        "rankine" => Ok(VortexCore::Rankine),
        other => Err(config_error(
            "core",
            format!("{other:?}"),
            "one of 'vatistas2', 'scully', 'rankine'",
        )),
    }
}

/// Velocities (m/s) induced at `points` (P, 3) by straight segments `a → b` (S, 3) with circulations `gamma` (S,)
/// and core radius `core_radius` (m), computed on `threads` threads (all available when None).
#[pyfunction]
#[pyo3(signature = (points, a, b, gamma, core_radius, core = "vatistas2", threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn biot_savart_velocities<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    gamma: PyReadonlyArray1<'py, f64>,
    core_radius: f64,
    core: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let core = parse_core(core)?;
    let pts = vec3s("points", &points)?;
    let a = vec3s("a", &a)?;
    let b = vec3s("b", &b)?;
    let g = floats(&gamma);
    if a.len() != b.len() || a.len() != g.len() {
        return Err(config_error(
            "gamma",
            format!("lengths a={}, b={}, gamma={}", a.len(), b.len(), g.len()),
            "the same number of segments in a, b and gamma",
        ));
    }
    if !(core_radius.is_finite() && core_radius >= 0.0) {
        return Err(config_error("core_radius", core_radius, "a finite number >= 0 (m)"));
    }
    let mut segs = Segments::with_capacity(a.len());
    for k in 0..a.len() {
        segs.push(&a[k], &b[k], g[k], core_radius * core_radius);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| config_error("threads", format!("{threads:?} ({e})"), "a usable thread count"))?;
    let out = py.detach(|| pool.install(|| biot_savart::induced_velocities(core, &segs, &pts)));
    Ok(to_array2(py, &out))
}

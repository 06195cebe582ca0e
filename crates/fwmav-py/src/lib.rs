//! Python bindings of `uvlm-core`: convert arrays, map errors to exceptions, release the GIL. No physics here.

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

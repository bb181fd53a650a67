//! The native module `armdyn._armdyn` of the `armdyn` Python package (PyO3 + rust-numpy,
//! abi3 for CPython ≥ 3.9). The Python layer (`python/armdyn`) wraps these functions into
//! the documented API; the stubs are in `python/armdyn/_armdyn.pyi`.

mod analysis;
mod c3d;
mod convert;
mod errors;
mod misc;
mod subject;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _armdyn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(c3d::read_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(c3d::write_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::analyze, m)?)?;
    m.add_function(wrap_pyfunction!(misc::bsp, m)?)?;
    m.add_function(wrap_pyfunction!(misc::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(misc::study, m)?)?;
    m.add_function(wrap_pyfunction!(misc::synth, m)?)?;
    m.add_function(wrap_pyfunction!(misc::virtual_lab, m)?)?;
    m.add_function(wrap_pyfunction!(misc::demo_cohort, m)?)?;
    m.add_class::<subject::Subject>()?;
    m.add_class::<analysis::NativeTrial>()?;
    m.add_class::<analysis::NativeData>()?;
    m.add_class::<analysis::RustBench>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

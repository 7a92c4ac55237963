//! The native half of the Python package `mmm` (`mmm._mmm`): the MMM suite's libraries with numpy
//! arrays. The pure-Python half (`python/mmm/`) holds the exceptions, warnings and type stubs.

use pyo3::prelude::*;

mod arrays;
mod capture;
mod errors;
mod motion;

#[pymodule]
fn _mmm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<motion::MotionFile>()?;
    m.add_class::<motion::Motion>()?;
    m.add_class::<capture::Capture>()?;
    m.add_function(wrap_pyfunction!(motion::read, m)?)?;
    m.add_function(wrap_pyfunction!(motion::write, m)?)?;
    m.add_function(wrap_pyfunction!(capture::read_capture, m)?)?;
    Ok(())
}

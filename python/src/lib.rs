//! The native half of the Python package `mmm` (`mmm._mmm`): the MMM suite's libraries with numpy
//! arrays. The pure-Python half (`python/mmm/`) holds the exceptions, warnings and type stubs.

use pyo3::prelude::*;

mod arrays;
mod capture;
mod errors;
mod fit;
mod handover;
mod json;
mod motion;
mod robot;

#[pymodule]
fn _mmm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<motion::MotionFile>()?;
    m.add_class::<motion::Motion>()?;
    m.add_class::<capture::Capture>()?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<robot::RobotMotion>()?;
    m.add_function(wrap_pyfunction!(motion::read, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(fit::joint_positions, m)?)?;
    m.add_function(wrap_pyfunction!(fit::virtual_markers, m)?)?;
    m.add_function(wrap_pyfunction!(robot::retarget, m)?)?;
    m.add_class::<handover::Database>()?;
    m.add_function(wrap_pyfunction!(motion::write, m)?)?;
    m.add_function(wrap_pyfunction!(capture::read_capture, m)?)?;
    Ok(())
}

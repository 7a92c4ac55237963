//! Library errors as the `mmm.Error` subclasses of `mmm/_errors.py`, and library warnings as
//! Python warnings of the `mmm.MmmWarning` subclass of their kind.

use std::error::Error as StdError;

use pyo3::prelude::*;
use pyo3::types::PyType;

/// Which `mmm.Error` subclass a failure raises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// An input could not be opened or read.
    Read,
    /// An input is malformed or of no supported format.
    Format,
    Fit,
    Model,
    Robot,
    Handover,
    Output,
    /// A bad argument value (raised as the base `mmm.Error`).
    Usage,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::Read => "ReadError",
            Kind::Format => "FormatError",
            Kind::Fit => "FitError",
            Kind::Model => "ModelError",
            Kind::Robot => "RobotError",
            Kind::Handover => "HandoverError",
            Kind::Output => "OutputError",
            Kind::Usage => "Error",
        }
    }
}

/// The exception of `kind` carrying the CLI's message for `error` (its causes, `a: b: c`).
pub fn raise(kind: Kind, error: &(dyn StdError + 'static)) -> PyErr {
    raise_message(kind, mmm::error::message(error))
}

/// The exception of `kind` with `message`.
pub fn raise_message(kind: Kind, message: String) -> PyErr {
    Python::attach(|py| match class(py, kind.class_name()) {
        Ok(class) => PyErr::from_type(class, message),
        Err(e) => e,
    })
}

/// A reading error: `Read` when the root cause is the operating system's, else `Format`.
pub fn read_error(error: &(dyn StdError + 'static)) -> PyErr {
    let mut cause = Some(error);
    let mut io = false;
    while let Some(e) = cause {
        io |= e.is::<std::io::Error>();
        cause = e.source();
    }
    raise(if io { Kind::Read } else { Kind::Format }, error)
}

/// A `Result` turned into a Python one with the exception of `kind`.
pub trait OrRaise<T> {
    /// The error as the `mmm.Error` subclass of `kind`.
    fn or_raise(self, kind: Kind) -> PyResult<T>;
    /// The error as `ReadError` or `FormatError` ([`read_error`]).
    fn or_read_error(self) -> PyResult<T>;
}

impl<T, E: StdError + 'static> OrRaise<T> for Result<T, E> {
    fn or_raise(self, kind: Kind) -> PyResult<T> {
        self.map_err(|e| raise(kind, &e))
    }

    fn or_read_error(self) -> PyResult<T> {
        self.map_err(|e| read_error(&e))
    }
}

/// Issues each warning with `warnings.warn` as the `mmm.MmmWarning` subclass of its kind (the
/// message is the CLI's, without its `warning[kind]:` prefix). A filter that turns warnings into
/// errors makes this raise.
pub fn warn_all(py: Python<'_>, warnings: &[mmm::Warning]) -> PyResult<()> {
    if warnings.is_empty() {
        return Ok(());
    }
    let classes = errors_module(py)?.getattr("WARNINGS")?;
    for warning in warnings {
        let class = classes.get_item(warning.kind.as_str())?;
        let class = class.cast_into::<PyType>()?;
        let message = std::ffi::CString::new(warning.to_string().replace('\0', " "))?;
        PyErr::warn(py, &class, &message, 1)?;
    }
    Ok(())
}

fn errors_module(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    py.import("mmm._errors")
}

fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyType>> {
    Ok(errors_module(py)?.getattr(name)?.cast_into::<PyType>()?)
}

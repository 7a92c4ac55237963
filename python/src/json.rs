//! Reports (serde values) as Python dicts, through the `json` module.

use pyo3::prelude::*;

/// `value` serialised and parsed by Python's `json.loads`: dicts, lists, floats, strings.
pub fn to_py(py: Python<'_>, value: &impl serde::Serialize) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

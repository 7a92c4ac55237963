//! numpy arrays from owned Rust buffers (moved into numpy, not copied) and back.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;

/// `values` as a (n,) array; the buffer is moved into numpy.
pub fn vector(py: Python<'_>, values: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    Array1::from_vec(values).into_pyarray(py)
}

/// `values` (rows × `columns`, row-major) as a (rows, columns) array, moved into numpy.
pub fn matrix(py: Python<'_>, values: Vec<f64>, columns: usize) -> Bound<'_, PyArray2<f64>> {
    let rows = values.len().checked_div(columns).unwrap_or(0);
    let values = if columns == 0 { Vec::new() } else { values };
    let array = Array2::from_shape_vec((rows, columns), values)
        .unwrap_or_else(|_| Array2::zeros((rows, columns)));
    array.into_pyarray(py)
}

/// Points (frames × `per_frame`, row-major) as a (frames, per_frame, 3) array, moved into numpy.
pub fn points(py: Python<'_>, xyz: Vec<[f64; 3]>, per_frame: usize) -> Bound<'_, PyArray3<f64>> {
    let frames = xyz.len().checked_div(per_frame).unwrap_or(0);
    let flat: Vec<f64> = if per_frame == 0 {
        Vec::new()
    } else {
        xyz.into_flattened()
    };
    let array = Array3::from_shape_vec((frames, per_frame, 3), flat)
        .unwrap_or_else(|_| Array3::zeros((frames, per_frame, 3)));
    array.into_pyarray(py)
}

/// Rows of 3 values as an owned list of triples.
pub fn triples(rows: numpy::ndarray::ArrayView2<'_, f64>) -> Vec<[f64; 3]> {
    rows.rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2]])
        .collect()
}

//! NumPy inputs: one check of dtype, shape and finiteness at the boundary, so the core only
//! ever sees rows of the right length. Every error names what was expected.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Rows of `dim` float32 values, copied out of a 1-D `(dim,)` or 2-D `(N, dim)` array.
pub struct Rows {
    /// The values, row-major.
    pub data: Vec<f32>,
    /// Number of rows (1 for a 1-D input).
    pub n: usize,
    /// The input was a single row (1-D): results are scalars or 1-D.
    pub single: bool,
}

/// What a caller may pass, for error messages: `(4,) or (N, 4)`.
fn shapes(dim: usize, batch: bool) -> String {
    if batch {
        format!("({dim},) or (N, {dim})")
    } else {
        format!("({dim},)")
    }
}

/// A short description of what was passed instead.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let dtype = obj
        .getattr("dtype")
        .and_then(|d| d.str().map(|s| s.to_string()));
    let shape = obj
        .getattr("shape")
        .and_then(|s| s.str().map(|s| s.to_string()));
    match (dtype, shape) {
        (Ok(d), Ok(s)) => format!("an array of dtype {d} and shape {s}"),
        _ => match obj.get_type().name() {
            Ok(n) => format!("a {n}"),
            Err(_) => "an object that is not an array".to_string(),
        },
    }
}

/// Checks and copies `obj`: float32, shape `(dim,)` (or `(N, dim)` if `batch`), finite.
pub fn rows(obj: &Bound<'_, PyAny>, dim: usize, batch: bool, what: &str) -> PyResult<Rows> {
    // Formatted only for an error: this runs on every call.
    let wrong = |got: String| {
        PyValueError::new_err(format!(
            "{what}: expected a float32 array of shape {}, got {got}",
            shapes(dim, batch)
        ))
    };
    let Ok(array) = obj.cast::<PyArrayDyn<f32>>() else {
        return Err(wrong(describe(obj)));
    };
    let (n, single) = match array.shape() {
        [d] if *d == dim => (1, true),
        [n, d] if batch && *d == dim => (*n, false),
        shape => return Err(wrong(format!("shape {shape:?}"))),
    };
    // A C-contiguous array is copied in one go, without numpy's borrow bookkeeping (we
    // only read a copy); any other layout is read element by element in row order.
    let data = match array.to_vec() {
        Ok(v) if array.is_c_contiguous() => v,
        _ => array.to_owned_array().iter().copied().collect(),
    };
    check_finite(&data, dim, what)?;
    Ok(Rows { data, n, single })
}

/// Refuses NaN and infinite values, naming the first one's row and column.
pub fn check_finite(data: &[f32], dim: usize, what: &str) -> PyResult<()> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PyValueError::new_err(format!(
            "{what}: value {} at row {}, column {} is not finite",
            data[i],
            i / dim.max(1),
            i % dim.max(1)
        ))),
    }
}

/// An `(n, m)` NumPy array of `data` (row-major, `n * m` values).
pub fn matrix<T: numpy::Element>(
    py: Python<'_>,
    data: Vec<T>,
    n: usize,
    m: usize,
) -> PyResult<Bound<'_, numpy::PyArray2<T>>> {
    let a = numpy::ndarray::Array2::from_shape_vec((n, m), data)
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(numpy::PyArray2::from_owned_array(py, a))
}

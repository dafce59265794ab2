//! NumPy arrays -> the library's layout ([`curvbake::arrays`] takes `Cow`s): C-contiguous,
//! aligned `float64` (n, 3) and `uint32` (m, 3) arrays are lent as they are; any other layout
//! (F-ordered, strided views, `float32`, `int32`/`int64`) is read once through numpy's view
//! into the buffer the library keeps (the welded mesh), so no array is copied twice.

use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::borrow::Cow;

/// A NumPy array held for reading: the array itself (readonly-borrowed, so Rust code never
/// writes it and numpy's borrow flags see the read), or the rows already converted.
pub enum Source<'py, T: numpy::Element, R> {
    Array(PyReadonlyArray2<'py, T>),
    Converted(Vec<R>),
}

/// Positions: `float64` arrays are held, other dtypes converted.
pub type Positions<'py> = Source<'py, f64, [f64; 3]>;
/// Triangles: `uint32` arrays are held, other dtypes converted.
pub type Triangles<'py> = Source<'py, u32, [u32; 3]>;

impl<T: numpy::Element + Copy> Source<'_, T, [T; 3]> {
    /// The rows for the library: lent when the array is C-contiguous and aligned, else read
    /// through numpy's view (any strides) into a buffer handed over to the library.
    pub fn rows(&mut self) -> Cow<'_, [[T; 3]]> {
        match self {
            // `as_slice` also accepts F-ordered memory: only C order is rows of 3.
            Source::Array(a) => match a
                .is_c_contiguous()
                .then(|| a.as_slice().ok())
                .flatten()
                .map(<[T]>::as_chunks::<3>)
            {
                Some((rows, [])) => Cow::Borrowed(rows),
                _ => Cow::Owned(
                    a.as_array()
                        .rows()
                        .into_iter()
                        .map(|r| [r[0], r[1], r[2]])
                        .collect(),
                ),
            },
            Source::Converted(v) => Cow::Owned(std::mem::take(v)),
        }
    }
}

/// Checks `a` is a 2-D array with 3 columns and at least one row; returns its row count.
fn shape_n3(a: &Bound<'_, PyUntypedArray>, what: &str, unit: &str) -> PyResult<usize> {
    let shape = a.shape();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape (n, 3), got {shape:?}"
        )));
    }
    if shape[0] == 0 {
        return Err(PyValueError::new_err(format!(
            "{what} is empty: the mesh has no {unit}"
        )));
    }
    Ok(shape[0])
}

fn as_untyped<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyUntypedArray>> {
    obj.cast::<PyUntypedArray>().cloned().map_err(|_| {
        PyValueError::new_err(format!(
            "{what} must be a numpy.ndarray, got {}",
            obj.get_type()
                .name()
                .map_or("?".to_string(), |n| n.to_string())
        ))
    })
}

/// `vertices` as positions: `float64` lent when C-contiguous and aligned, else (`float32`, any
/// strides) converted into the library's buffer. Non-finite values are left for the library's
/// check to name.
pub fn positions<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Positions<'py>> {
    let obj = &aligned(obj)?;
    let a = as_untyped(obj, "vertices")?;
    shape_n3(&a, "vertices", "vertices")?;
    if let Ok(f) = obj.cast::<PyArray2<f64>>() {
        return Ok(Source::Array(f.try_readonly().map_err(borrow_err)?));
    }
    if let Ok(f) = obj.cast::<PyArray2<f32>>() {
        let ro = f.try_readonly().map_err(borrow_err)?;
        let v = ro
            .as_array()
            .rows()
            .into_iter()
            .map(|r| [r[0] as f64, r[1] as f64, r[2] as f64])
            .collect();
        return Ok(Source::Converted(v));
    }
    Err(PyValueError::new_err(format!(
        "vertices must be float32 or float64, got {}",
        dtype_name(&a)
    )))
}

/// `obj`, or an aligned copy of it when its data is not aligned for its type (numpy's views
/// of unaligned memory cannot be read element by element safely).
fn aligned<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    match obj.cast::<PyUntypedArray>() {
        Ok(a) if !a.is_aligned() => obj
            .py()
            .import("numpy")?
            .call_method1("ascontiguousarray", (obj,)),
        _ => Ok(obj.clone()),
    }
}

fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype().to_string()
}

fn borrow_err(e: numpy::BorrowError) -> PyErr {
    PyValueError::new_err(format!("array is being written elsewhere: {e}"))
}

/// One face index as `u32`, or the ValueError naming it.
fn index_u32(v: i64, face: usize, corner: usize) -> PyResult<u32> {
    if v < 0 {
        return Err(PyValueError::new_err(format!(
            "faces[{face}, {corner}] = {v} is negative"
        )));
    }
    u32::try_from(v).map_err(|_| {
        PyValueError::new_err(format!(
            "faces[{face}, {corner}] = {v} is beyond the 32-bit vertex indices curvbake supports"
        ))
    })
}

fn convert_signed<'py, T: numpy::Element + Copy + Into<i64>>(
    f: &Bound<'py, PyArray2<T>>,
) -> PyResult<Triangles<'py>> {
    let ro = f.try_readonly().map_err(borrow_err)?;
    let view = ro.as_array();
    let mut out = Vec::with_capacity(view.nrows());
    for (i, r) in view.rows().into_iter().enumerate() {
        out.push([
            index_u32(r[0].into(), i, 0)?,
            index_u32(r[1].into(), i, 1)?,
            index_u32(r[2].into(), i, 2)?,
        ]);
    }
    Ok(Source::Converted(out))
}

/// `faces` as triangles: `uint32` lent when C-contiguous and aligned, `int32`/`int64` (or
/// strided `uint32`) converted; negative or over-wide indices are a ValueError here, indices
/// beyond the vertex count are the library's check.
pub fn triangles<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Triangles<'py>> {
    let obj = &aligned(obj)?;
    let a = as_untyped(obj, "faces")?;
    shape_n3(&a, "faces", "triangles")?;
    if let Ok(f) = obj.cast::<PyArray2<u32>>() {
        return Ok(Source::Array(f.try_readonly().map_err(borrow_err)?));
    }
    if let Ok(f) = obj.cast::<PyArray2<i64>>() {
        return convert_signed(f);
    }
    if let Ok(f) = obj.cast::<PyArray2<i32>>() {
        return convert_signed(f);
    }
    Err(PyValueError::new_err(format!(
        "faces must be int32, int64 or uint32, got {}",
        dtype_name(&a)
    )))
}

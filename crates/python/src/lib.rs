//! `curvbake._curvbake`, the extension module of the `curvbake` Python package: type
//! conversion (NumPy arrays via `input`, keyword options -> the CLI's flags), the GIL
//! released around every library call (`run`), and library errors mapped to the package's
//! exception classes. Every behaviour is the library's: [`curvbake::arrays`] for arrays, the
//! file-level calls in `job`. The Python side (`curvbake/__init__.py`) holds the documented
//! signatures.

mod input;
mod job;
mod run;

use curvbake::{Error, ErrorKind};
use job::Flags;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// The package's exception for a library error, by its kind (classes in
/// `curvbake/errors.py`); the message is the CLI's one line.
fn to_pyerr(py: Python<'_>, err: Error) -> PyErr {
    let name = match err.kind() {
        ErrorKind::Input => "InputError",
        ErrorKind::ResourceLimit => "ResourceError",
        ErrorKind::Usage => "UsageError",
        ErrorKind::Io => "IoError",
    };
    match py
        .import("curvbake.errors")
        .and_then(|m| m.getattr(name))
        .and_then(|c| c.call1((err.to_string(),)))
    {
        Ok(exc) => PyErr::from_value(exc),
        Err(e) => e,
    }
}

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The curvature of a mesh given as arrays (see `curvbake.curvature`): returns
/// `(mean, k1, k2, dir1, dir2, info)`, the principal entries `None` unless asked for.
#[pyfunction]
#[pyo3(signature = (vertices, faces, preset="auto", scale=None, method=None, normalize=None, principal=false, threads=None))]
#[allow(clippy::too_many_arguments)]
fn curvature<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: &Bound<'py, PyAny>,
    preset: &str,
    scale: Option<f64>,
    method: Option<&str>,
    normalize: Option<&str>,
    principal: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    if scale.is_some() {
        return Err(to_pyerr(
            py,
            Error::usage(
                "scale= (the estimate's length scale) is not supported by this curvbake library yet",
            ),
        ));
    }
    let flags = Flags {
        preset: Some(preset.into()),
        method: method.map(Into::into),
        normalize: normalize.map(Into::into),
        principal,
        ..Flags::default()
    };
    let opts = job::curvature_options(&flags).map_err(|e| to_pyerr(py, e))?;
    let mut pos = input::positions(vertices)?;
    let mut tri = input::triangles(faces)?;
    let (p, t) = (pos.rows(), tri.rows());
    let address = match &p {
        std::borrow::Cow::Borrowed(s) => Some(s.as_ptr() as usize),
        std::borrow::Cow::Owned(_) => None,
    };
    if let Err(e) = curvbake::arrays::check(&p, &t) {
        return Err(PyValueError::new_err(e.to_string()));
    }
    let out = run::detached_stage(py, threads, || {
        let clock = std::time::Instant::now();
        let c = curvbake::arrays::curvature(p, t, &opts);
        c.map(|c| (c, clock.elapsed().as_secs_f64()))
    })?;
    let (c, library_seconds) = out.map_err(|e| to_pyerr(py, e))?;
    py.check_signals()?;
    let info = PyDict::new(py);
    info.set_item("welded_vertices", c.welded_vertices)?;
    info.set_item("reordered", c.reordered)?;
    info.set_item("estimate_seconds", c.estimate_seconds)?;
    info.set_item("library_seconds", library_seconds)?;
    info.set_item("normalization_factor", c.normalization_factor)?;
    info.set_item("warnings", c.warnings.clone())?;
    info.set_item("positions_address", address)?;
    let mean = c.mean.into_pyarray(py);
    let none = || py.None().into_bound(py);
    let (k1, k2, d1, d2) = match c.principal {
        Some(pr) => (
            pr.k1.into_pyarray(py).into_any(),
            pr.k2.into_pyarray(py).into_any(),
            PyArray2::from_vec2(py, &pr.dir1.iter().map(|d| d.to_vec()).collect::<Vec<_>>())?
                .into_any(),
            PyArray2::from_vec2(py, &pr.dir2.iter().map(|d| d.to_vec()).collect::<Vec<_>>())?
                .into_any(),
        ),
        None => (none(), none(), none(), none()),
    };
    let tuple = (mean, k1, k2, d1, d2, info).into_pyobject(py)?;
    Ok(tuple.into_any())
}

/// A Python value as a string option (str, or int/float written as the CLI would take it).
fn opt_str(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = v.extract::<String>() {
        return Ok(s);
    }
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyValueError::new_err("expected a string, got a bool"));
    }
    Ok(v.str()?.to_string())
}

/// A string list option: a str (comma-separated where the CLI takes a list) or a sequence.
fn opt_list(v: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if let Ok(s) = v.extract::<String>() {
        return Ok(vec![s]);
    }
    if let Ok(l) = v.extract::<Vec<String>>() {
        return Ok(l);
    }
    Ok(vec![opt_str(v)?])
}

/// The keyword options of `bake`/`bake_many` as the CLI's flags (underscores for dashes).
fn flags_from(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Call> {
    let (mut f, mut report, mut threads) = (Flags::default(), None, None);
    let Some(options) = options else {
        return Ok(Call::default());
    };
    for (k, v) in options.iter() {
        let key: String = k.extract()?;
        let bad = |e: PyErr| {
            to_pyerr(
                py,
                Error::usage(format!("--{}: {e}", key.replace('_', "-"))),
            )
        };
        if v.is_none() {
            continue;
        }
        match key.as_str() {
            "preset" => f.preset = Some(opt_str(&v).map_err(bad)?),
            "method" => f.method = Some(opt_str(&v).map_err(bad)?),
            "rings" => f.rings = Some(v.extract().map_err(bad)?),
            "radius" => f.radius = Some(v.extract().map_err(bad)?),
            "radius_edges" => f.radius_edges = Some(v.extract().map_err(bad)?),
            "degree" => f.degree = Some(v.extract().map_err(bad)?),
            "smooth" => f.smooth = Some(v.extract().map_err(bad)?),
            "normalize" => f.normalize = Some(opt_str(&v).map_err(bad)?),
            "attribute" => f.attribute = Some(opt_str(&v).map_err(bad)?),
            "pack" => f.pack = Some(opt_str(&v).map_err(bad)?),
            "replace_vertex_colors" => f.replace_vertex_colors = v.extract().map_err(bad)?,
            "principal" => f.principal = v.extract().map_err(bad)?,
            "morph_targets" => f.morph_targets = v.extract().map_err(bad)?,
            "weld_tolerance" => f.weld_tolerance = Some(v.extract().map_err(bad)?),
            "space" => f.space = Some(opt_str(&v).map_err(bad)?),
            "obj_normals" => f.obj_normals = Some(opt_str(&v).map_err(bad)?),
            "obj_crease_angle" => f.obj_crease_angle = Some(v.extract().map_err(bad)?),
            "allow_external_uris" => f.allow_external_uris = v.extract().map_err(bad)?,
            "overwrite_input" => f.overwrite_input = v.extract().map_err(bad)?,
            "effects" => f.effects = Some(opt_list(&v).map_err(bad)?.join(",")),
            "material" | "materials" => f.materials = opt_list(&v).map_err(bad)?,
            "max_memory" => f.max_memory = Some(opt_str(&v).map_err(bad)?),
            "scale" => f.scale = Some(opt_str(&v).map_err(bad)?),
            "scale_from" => f.scale_from = Some(v.extract::<PathBuf>().map_err(bad)?),
            "same_scale" => f.same_scale = v.extract().map_err(bad)?,
            // `from` is a Python keyword: `from_=` (or `**{"from": ...}`).
            "from" | "from_" => f.from = Some(v.extract::<PathBuf>().map_err(bad)?),
            "profile" => f.profile = Some(profile(py, &v).map_err(bad)?),
            "report" => report = Some(v.extract::<PathBuf>().map_err(bad)?),
            "threads" => threads = Some(v.extract::<usize>().map_err(bad)?),
            _ => {
                return Err(to_pyerr(
                    py,
                    Error::usage(format!(
                        "unknown option '{key}' (options are the `curvbake bake` flags with '_' for '-')"
                    )),
                ))
            }
        }
    }
    Ok(Call {
        flags: f,
        report,
        threads,
    })
}

/// `profile=`: a path, or the profile itself (a dict, as `calibrate` returns it).
fn profile(py: Python<'_>, v: &Bound<'_, PyAny>) -> PyResult<curvbake::job::Profile> {
    if v.is_instance_of::<PyDict>() {
        let text: String = py.import("json")?.call_method1("dumps", (v,))?.extract()?;
        let json = serde_json::from_str(&text).map_err(|e| PyValueError::new_err(e.to_string()))?;
        return Ok(curvbake::job::Profile::Json(json));
    }
    Ok(curvbake::job::Profile::File(v.extract::<PathBuf>()?))
}

/// The keyword options of one call: the bake's flags, and what is not a flag of every bake.
#[derive(Default)]
struct Call {
    flags: Flags,
    /// `report=` (one bake only).
    report: Option<PathBuf>,
    /// `threads=`: the call's rayon pool size.
    threads: Option<usize>,
}

/// Bakes one file (see `curvbake.bake`); returns the report.
#[pyfunction]
#[pyo3(signature = (input, output, **options))]
fn bake<'py>(
    py: Python<'py>,
    input: PathBuf,
    output: PathBuf,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let c = flags_from(py, options)?;
    let r = run::detached(py, c.threads, |_| {
        job::bake_file(&input, &output, c.report.clone(), &c.flags)
    })?;
    json_to_py(py, &r.map_err(|e| to_pyerr(py, e))?)
}

/// Bakes many files into a folder (see `curvbake.bake_many`); returns the summary entries.
#[pyfunction]
#[pyo3(signature = (inputs, out_dir, **options))]
fn bake_many<'py>(
    py: Python<'py>,
    inputs: Vec<PathBuf>,
    out_dir: PathBuf,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyList>> {
    let c = flags_from(py, options)?;
    if c.report.is_some() {
        let msg = "--report is per file; with --out-dir the --summary JSON has every file's result";
        return Err(to_pyerr(py, Error::usage(msg)));
    }
    let r = run::detached(py, c.threads, |cancel| {
        job::bake_many(&inputs, &out_dir, &c.flags, cancel)
    })?;
    let entries = r.map_err(|e| to_pyerr(py, e))?;
    let list = PyList::empty(py);
    for e in &entries {
        list.append(json_to_py(py, e)?)?;
    }
    Ok(list)
}

/// `curvbake inspect`'s text for a file.
#[pyfunction]
#[pyo3(signature = (path, allow_external_uris=false))]
fn inspect(py: Python<'_>, path: PathBuf, allow_external_uris: bool) -> PyResult<String> {
    run::detached(py, None, |_| job::inspect(&path, allow_external_uris))?
        .map_err(|e| to_pyerr(py, e))
}

/// `curvbake shader`'s snippet.
#[pyfunction]
fn shader(py: Python<'_>, lang: &str, effects: &str) -> PyResult<String> {
    job::shader(lang, effects).map_err(|e| to_pyerr(py, e))
}

/// `curvbake calibrate`'s profile, written to `output` and returned.
#[pyfunction]
#[pyo3(signature = (input, output, effects=None, materials=Vec::new(), radii=Vec::new(), rays=None, ao_distance=None, albedo=None, seed=None, weld_tolerance=None, allow_external_uris=false, threads=None))]
#[allow(clippy::too_many_arguments)]
fn calibrate<'py>(
    py: Python<'py>,
    input: PathBuf,
    output: PathBuf,
    effects: Option<String>,
    materials: Vec<String>,
    radii: Vec<f64>,
    rays: Option<usize>,
    ao_distance: Option<f64>,
    albedo: Option<f64>,
    seed: Option<u64>,
    weld_tolerance: Option<f64>,
    allow_external_uris: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let c = job::CalibrateFlags {
        effects,
        materials,
        radii,
        rays,
        ao_distance,
        albedo,
        seed,
        weld_tolerance,
        allow_external_uris,
    };
    let r = run::detached(py, threads, |_| job::calibrate(&input, &output, &c))?;
    json_to_py(py, &r.map_err(|e| to_pyerr(py, e))?)
}

/// The input files `bake_many` bakes for `inputs` (files, folders' .gltf/.glb/.obj files).
#[pyfunction]
fn expand_inputs(py: Python<'_>, inputs: Vec<PathBuf>) -> PyResult<Vec<PathBuf>> {
    curvbake::job::batch::expand_inputs(&inputs).map_err(|e| to_pyerr(py, e))
}

/// The output path `bake_many` gives `input` in `out_dir`.
#[pyfunction]
fn output_for(input: PathBuf, out_dir: PathBuf) -> PathBuf {
    curvbake::job::batch::output_for(&input, &out_dir)
}

#[pymodule]
fn _curvbake(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(curvature, m)?)?;
    m.add_function(wrap_pyfunction!(bake, m)?)?;
    m.add_function(wrap_pyfunction!(bake_many, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(shader, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(output_for, m)?)?;
    m.add_function(wrap_pyfunction!(expand_inputs, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

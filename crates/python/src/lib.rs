//! The native half of the `curvlod` Python package (`curvlod._curvlod`): numpy arrays in,
//! numpy arrays out, over the same crates as the CLI. The Python half (`python/curvlod`)
//! checks and converts arguments, holds the docstrings and runs batches on Ray.
//!
//! Every function that computes releases the GIL (`Python::detach`) while it does: two Python
//! threads simplify two meshes at once. Errors become `OSError` when the operating system
//! refused (a missing file, no permission) and `ValueError` otherwise, with the CLI's messages.
#![warn(missing_docs)]

use std::path::{Path, PathBuf};

use curvlod_batch::{LodJob, Summary, Task};
use curvlod_decimate::{CollapseRecord, Engine, SimplifyOptions, Target};
use curvlod_mesh::{Attributes, Mesh, MeshBuilder, MeshParts, Vec2, Vec3, Vec4, VertexScalar};
use numpy::ndarray::{Array1, Array2, ArrayView2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// An error as Python sees it: `OSError` if an I/O error is anywhere in the chain, else
/// `ValueError`; the message is the CLI's (`{e:#}`, every cause after a colon).
fn py_err(e: anyhow::Error) -> PyErr {
    let io = e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some()
            || c.downcast_ref::<curvlod_io::Error>()
                .is_some_and(|e| matches!(e.kind, curvlod_io::ErrorKind::Io(_)))
    });
    let message = format!("{e:#}");
    if io {
        PyOSError::new_err(message)
    } else {
        PyValueError::new_err(message)
    }
}

fn value_err(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// The decimation engine Python names: `None` is the default ([`Engine::default`]),
/// `"greedy"` and `"passes"` the two engines of `curvlod_decimate`. The one place that maps
/// Python's engine names to the option.
fn engine_from(engine: Option<&str>, options: &mut SimplifyOptions) -> PyResult<()> {
    options.engine = match engine {
        None => Engine::default(),
        Some("greedy") => Engine::Greedy,
        Some("passes") => Engine::Passes,
        Some(other) => {
            return Err(value_err(format!(
                "unknown engine {other:?}: expected None, \"greedy\" or \"passes\""
            )))
        }
    };
    Ok(())
}

/// Positions from a `(V, 3)` float32 array (any strides).
fn positions_of(points: ArrayView2<f32>) -> PyResult<Vec<Vec3>> {
    if points.ncols() != 3 {
        return Err(value_err(format!(
            "points must have shape (n, 3), not {:?}",
            points.shape()
        )));
    }
    Ok(points
        .rows()
        .into_iter()
        .map(|r| Vec3::new(r[0], r[1], r[2]))
        .collect())
}

/// Triangles from a `(T, 3)` int64 array (any strides), each index checked to be a position.
fn triangles_of(triangles: ArrayView2<i64>, positions: usize) -> PyResult<Vec<[u32; 3]>> {
    if triangles.ncols() != 3 {
        return Err(value_err(format!(
            "triangles must have shape (n, 3), not {:?}",
            triangles.shape()
        )));
    }
    let mut out = Vec::with_capacity(triangles.nrows());
    for (t, r) in triangles.rows().into_iter().enumerate() {
        let mut tri = [0u32; 3];
        for k in 0..3 {
            let i = r[k];
            if i < 0 || i as u64 >= positions as u64 {
                return Err(value_err(format!(
                    "triangle {t} refers to position {i}, but there are only {positions} positions"
                )));
            }
            tri[k] = i as u32;
        }
        out.push(tri);
    }
    Ok(out)
}

/// The mesh a file of these points and triangles reads as: bit-identical positions welded,
/// as every reader of `curvlod-io` does, so results equal the CLI's on the same data.
fn mesh_of(points: ArrayView2<f32>, triangles: ArrayView2<i64>) -> PyResult<Mesh> {
    let positions = positions_of(points)?;
    let triangles = triangles_of(triangles, positions.len())?;
    if triangles.is_empty() {
        return Err(value_err("the mesh has no triangles"));
    }
    let mut b = MeshBuilder::new();
    b.add_vertices(&positions);
    b.add_triangles(triangles);
    b.build().map_err(|e| value_err(e.to_string()))
}

fn points_array<'py>(py: Python<'py>, positions: &[Vec3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = positions
        .iter()
        .flat_map(|p| [p.x as f64, p.y as f64, p.z as f64])
        .collect();
    Array2::from_shape_vec((positions.len(), 3), flat)
        .expect("3 values per position")
        .into_pyarray(py)
}

fn triangles_array<'py>(py: Python<'py>, triangles: &[[u32; 3]]) -> Bound<'py, PyArray2<i32>> {
    let flat: Vec<i32> = triangles.iter().flatten().map(|&i| i as i32).collect();
    Array2::from_shape_vec((triangles.len(), 3), flat)
        .expect("3 indices per triangle")
        .into_pyarray(py)
}

/// Points (float64) and triangles (int32), as `simplify` returns them.
type Arrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i32>>);

/// The collapses of a `simplify` run, for `replay`. `numpy.asarray(collapses)` is the
/// `(n, 2)` int32 array of `[kept, removed]` position pairs that `fast_simplification` returns.
#[pyclass(module = "curvlod._curvlod", frozen)]
struct Collapses {
    record: CollapseRecord,
    positions: usize,
    triangles: usize,
}

#[pymethods]
impl Collapses {
    fn __len__(&self) -> usize {
        self.record.collapses().len()
    }

    #[pyo3(signature = (dtype=None, copy=None))]
    fn __array__<'py>(
        &self,
        py: Python<'py>,
        dtype: Option<Bound<'py, PyAny>>,
        copy: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let _ = copy;
        let pairs = self.pairs(py).into_any();
        match dtype {
            Some(d) if !d.is_none() => pairs.call_method1("astype", (d,)),
            _ => Ok(pairs),
        }
    }

    /// `(n, 2)` int32: collapse `i` merged position `pairs[i, 1]` into `pairs[i, 0]`.
    #[getter]
    fn pairs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i32>> {
        let flat: Vec<i32> = self
            .record
            .collapses()
            .iter()
            .flat_map(|c| [c.kept as i32, c.removed as i32])
            .collect();
        Array2::from_shape_vec((flat.len() / 2, 2), flat)
            .expect("2 per collapse")
            .into_pyarray(py)
    }

    /// `(n, 3)` float64: where the kept position went.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p: Vec<Vec3> = self.record.collapses().iter().map(|c| c.position).collect();
        points_array(py, &p)
    }

    /// `(n,)` float32: each collapse's error, relative to the bounding-box diagonal.
    #[getter]
    fn errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        let e: Vec<f32> = self.record.collapses().iter().map(|c| c.error).collect();
        Array1::from(e).into_pyarray(py)
    }

    /// `(n,)` int64: triangles left after each collapse.
    #[getter]
    fn triangles_after<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let t: Vec<i64> = self
            .record
            .collapses()
            .iter()
            .map(|c| c.triangles_after as i64)
            .collect();
        Array1::from(t).into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "<curvlod.Collapses: {} collapses of a mesh of {} positions and {} triangles>",
            self.record.collapses().len(),
            self.positions,
            self.triangles
        )
    }
}

/// See `curvlod.simplify`. `target_count` is resolved by the Python side; `None` with a
/// `max_error` simplifies as far as the bound allows.
#[pyfunction]
#[pyo3(signature = (points, triangles, target_count, max_error, curvature_weight, radii, lock_border, return_collapses, engine))]
#[allow(clippy::too_many_arguments)]
fn simplify<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    triangles: PyReadonlyArray2<'py, i64>,
    target_count: Option<usize>,
    max_error: Option<f32>,
    curvature_weight: f32,
    radii: Vec<f64>,
    lock_border: bool,
    return_collapses: bool,
    engine: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut options = SimplifyOptions::default();
    options.target = Target::Triangles(target_count.unwrap_or(0));
    options.max_error = max_error;
    options.lock_border = lock_border;
    engine_from(engine.as_deref(), &mut options)?;
    let (points, triangles) = (points.as_array(), triangles.as_array());
    let result = py.detach(|| -> PyResult<_> {
        let mesh = mesh_of(points, triangles)?;
        options.guidance =
            curvlod_batch::guidance(&mesh, curvature_weight, &radii, false).map_err(py_err)?;
        let out =
            curvlod_decimate::simplify(&mesh, &options).map_err(|e| value_err(e.to_string()))?;
        Ok((mesh.vertex_count(), mesh.triangle_count(), out))
    });
    let (positions, input_triangles, out) = result?;
    let p = points_array(py, out.mesh.positions());
    let t = triangles_array(py, out.mesh.triangles());
    if return_collapses {
        let c = Collapses {
            record: out.record,
            positions,
            triangles: input_triangles,
        };
        Ok((p, t, c).into_pyobject(py)?.into_any())
    } else {
        Ok((p, t).into_pyobject(py)?.into_any())
    }
}

/// See `curvlod.replay`.
#[pyfunction]
fn replay<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    triangles: PyReadonlyArray2<'py, i64>,
    collapses: PyRef<'py, Collapses>,
    count: usize,
) -> PyResult<Arrays<'py>> {
    let (points, triangles) = (points.as_array(), triangles.as_array());
    let c: &Collapses = &collapses;
    let level = py.detach(|| -> PyResult<Mesh> {
        let mesh = mesh_of(points, triangles)?;
        if mesh.vertex_count() != c.positions || mesh.triangle_count() != c.triangles {
            return Err(value_err(format!(
                "these collapses were made on a mesh of {} positions and {} triangles; this one \
                 has {} and {}: replay needs the mesh given to simplify",
                c.positions,
                c.triangles,
                mesh.vertex_count(),
                mesh.triangle_count()
            )));
        }
        c.record
            .replay(&mesh, count)
            .map_err(|e| value_err(e.to_string()))
    })?;
    Ok((
        points_array(py, level.positions()),
        triangles_array(py, level.triangles()),
    ))
}

/// See `curvlod.curvature`: `(len(points), len(radii))` float32, NaN where undefined. Rows
/// follow the points given, duplicates included.
#[pyfunction]
fn curvature<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    triangles: PyReadonlyArray2<'py, i64>,
    radii: Vec<f64>,
    absolute: bool,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (points, triangles) = (points.as_array(), triangles.as_array());
    let values = py.detach(|| -> PyResult<Array2<f32>> {
        let mesh = mesh_of(points, triangles)?;
        let options = curvlod_curvature::ControlSphereOptions::default().with_absolute(absolute);
        let field = curvlod_curvature::control_sphere(&mesh, &radii, &options)
            .map_err(|e| value_err(format!("cannot compute the curvature: {e}")))?;
        let rows = welded_index(&positions_of(points)?, mesh.positions());
        let mut out = Array2::<f32>::zeros((rows.len(), radii.len()));
        for (r, &w) in rows.iter().enumerate() {
            for (s, scale) in field.scales.iter().enumerate() {
                out[[r, s]] = scale.curvature[w as usize];
            }
        }
        Ok(out)
    })?;
    Ok(values.into_pyarray(py))
}

/// For each input point, its position in `welded` (bit-identical, `-0.0` equal to `0.0`, as
/// the builder welds).
fn welded_index(points: &[Vec3], welded: &[Vec3]) -> Vec<u32> {
    if points.len() == welded.len() {
        return (0..points.len() as u32).collect();
    }
    let key = |p: &Vec3| {
        p.to_array()
            .map(|c| if c == 0.0 { 0u32 } else { c.to_bits() })
    };
    let index: std::collections::HashMap<[u32; 3], u32> = welded
        .iter()
        .enumerate()
        .map(|(i, p)| (key(p), i as u32))
        .collect();
    points.iter().map(|p| index[&key(p)]).collect()
}

/// See `curvlod.read`.
#[pyfunction]
fn read<'py>(py: Python<'py>, path: PathBuf) -> PyResult<(Arrays<'py>, Bound<'py, PyDict>)> {
    let model = py.detach(|| curvlod_io::read(&path)).map_err(|e| {
        py_err(anyhow::Error::new(e).context(format!("cannot read {}", path.display())))
    })?;
    let mesh = &model.mesh;
    let attrs = PyDict::new(py);
    if !mesh.wedges_are_positions() || !mesh.attributes().is_empty() {
        let wp: Vec<i64> = mesh.wedge_positions().iter().map(|&i| i as i64).collect();
        attrs.set_item("wedge_positions", Array1::from(wp).into_pyarray(py))?;
        attrs.set_item("corners", triangles_array(py, mesh.corners()))?;
    }
    let a = mesh.attributes();
    if let Some(n) = &a.normals {
        attrs.set_item("normals", vec3_array(py, n))?;
    }
    if !a.uvs.is_empty() {
        let sets = PyList::empty(py);
        for set in &a.uvs {
            let flat: Vec<f32> = set.iter().flat_map(|v| [v.x, v.y]).collect();
            sets.append(
                Array2::from_shape_vec((set.len(), 2), flat)
                    .expect("2")
                    .into_pyarray(py),
            )?;
        }
        attrs.set_item("uvs", sets)?;
    }
    if let Some(c) = &a.colors {
        let flat: Vec<f32> = c.iter().flat_map(|v| v.to_array()).collect();
        attrs.set_item(
            "colors",
            Array2::from_shape_vec((c.len(), 4), flat)
                .expect("4")
                .into_pyarray(py),
        )?;
    }
    if !mesh.materials().is_empty() {
        let m: Vec<i64> = mesh.materials().iter().map(|&i| i as i64).collect();
        attrs.set_item("materials", Array1::from(m).into_pyarray(py))?;
    }
    if !mesh.scalars().is_empty() {
        let s = PyDict::new(py);
        for scalar in mesh.scalars() {
            s.set_item(
                &scalar.name,
                Array1::from(scalar.values.clone()).into_pyarray(py),
            )?;
        }
        attrs.set_item("scalars", s)?;
    }
    Ok((
        (
            points_array(py, mesh.positions()),
            triangles_array(py, mesh.triangles()),
        ),
        attrs,
    ))
}

fn vec3_array<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
    Array2::from_shape_vec((v.len(), 3), flat)
        .expect("3")
        .into_pyarray(py)
}

fn rows_of<const N: usize>(a: ArrayView2<f32>, what: &str) -> PyResult<Vec<[f32; N]>> {
    if a.ncols() != N {
        return Err(value_err(format!(
            "{what} must have shape (n, {N}), not {:?}",
            a.shape()
        )));
    }
    Ok(a.rows()
        .into_iter()
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

/// See `curvlod.write`: the attributes come as `read` returns them (already converted to
/// float32 / int64 arrays by the Python side).
#[pyfunction]
#[pyo3(signature = (path, points, triangles, attributes=None))]
fn write<'py>(
    py: Python<'py>,
    path: PathBuf,
    points: PyReadonlyArray2<'py, f32>,
    triangles: PyReadonlyArray2<'py, i64>,
    attributes: Option<Bound<'py, PyDict>>,
) -> PyResult<()> {
    let positions = positions_of(points.as_array())?;
    let tris = triangles_of(triangles.as_array(), positions.len())?;
    let mut parts = MeshParts {
        positions,
        triangles: tris,
        ..MeshParts::default()
    };
    if let Some(a) = attributes {
        let get = |k: &str| a.get_item(k);
        if let Some(w) = get("wedge_positions")? {
            let w: PyReadonlyArray1<i64> = w.extract()?;
            parts.wedge_positions = w
                .as_array()
                .iter()
                .map(|&i| {
                    u32::try_from(i)
                        .map_err(|_| value_err(format!("wedge position {i} is out of range")))
                })
                .collect::<PyResult<_>>()?;
        }
        if let Some(c) = get("corners")? {
            let c: PyReadonlyArray2<i64> = c.extract()?;
            parts.corners = triangles_of(c.as_array(), parts.wedge_positions.len())?;
        }
        let mut attrs = Attributes::default();
        if let Some(n) = get("normals")? {
            let n: PyReadonlyArray2<f32> = n.extract()?;
            attrs.normals = Some(
                rows_of::<3>(n.as_array(), "normals")?
                    .into_iter()
                    .map(Vec3::from)
                    .collect(),
            );
        }
        if let Some(u) = get("uvs")? {
            for set in u.try_iter()? {
                let set: PyReadonlyArray2<f32> = set?.extract()?;
                attrs.uvs.push(
                    rows_of::<2>(set.as_array(), "uvs")?
                        .into_iter()
                        .map(Vec2::from)
                        .collect(),
                );
            }
        }
        if let Some(c) = get("colors")? {
            let c: PyReadonlyArray2<f32> = c.extract()?;
            attrs.colors = Some(
                rows_of::<4>(c.as_array(), "colors")?
                    .into_iter()
                    .map(Vec4::from)
                    .collect(),
            );
        }
        parts.attributes = attrs;
        if let Some(m) = get("materials")? {
            let m: PyReadonlyArray1<i64> = m.extract()?;
            parts.materials = m
                .as_array()
                .iter()
                .map(|&i| {
                    u32::try_from(i).map_err(|_| value_err(format!("material {i} is out of range")))
                })
                .collect::<PyResult<_>>()?;
        }
        if let Some(s) = get("scalars")? {
            let s = s.cast_into::<PyDict>()?;
            for (name, values) in s.iter() {
                let values: PyReadonlyArray1<f32> = values.extract()?;
                parts.scalars.push(VertexScalar {
                    name: name.extract()?,
                    values: values.as_array().to_vec(),
                });
            }
        }
    }
    py.detach(|| -> anyhow::Result<()> {
        let mesh = Mesh::from_parts(parts)?;
        write_mesh(&path, &mesh)
    })
    .map_err(py_err)
}

fn write_mesh(path: &Path, mesh: &Mesh) -> anyhow::Result<()> {
    // The format by extension, as `curvlod_io::read` chooses its reader (the model's
    // `format` only says what a reader read; a writer ignores it).
    let model = curvlod_io::Model::from_mesh(
        curvlod_io::Format::Ply(curvlod_io::PlyEncoding::BinaryLittleEndian),
        mesh.clone(),
    );
    curvlod_io::write(path, &model, &curvlod_io::GlbOptions::default())?;
    Ok(())
}

fn job_of(job_json: &str) -> PyResult<LodJob> {
    serde_json::from_str(job_json).map_err(|e| value_err(format!("bad LOD options: {e}")))
}

/// The defaults of `curvlod lod`, as JSON.
#[pyfunction]
fn default_job() -> String {
    serde_json::to_string(&LodJob::default()).expect("plain data")
}

/// See `curvlod.lod`: the report as `curvlod lod --json` prints it.
#[pyfunction]
fn lod(py: Python<'_>, path_in: PathBuf, path_out: PathBuf, job_json: &str) -> PyResult<String> {
    let job = job_of(job_json)?;
    let report = py
        .detach(|| curvlod_batch::lod_file(&path_in, &path_out, &job, &|_| {}))
        .map_err(py_err)?;
    Ok(serde_json::to_string(&report).expect("plain data"))
}

/// The batch's files and their outputs: `[(input, output, record)]`.
#[pyfunction]
fn batch_plan(
    py: Python<'_>,
    inputs: Vec<String>,
    out_dir: PathBuf,
) -> PyResult<Vec<(String, String, String)>> {
    let tasks = py
        .detach(|| curvlod_batch::plan(&inputs, &out_dir))
        .map_err(py_err)?;
    Ok(tasks
        .into_iter()
        .map(|t| {
            (
                t.input.display().to_string(),
                t.output.display().to_string(),
                t.record.display().to_string(),
            )
        })
        .collect())
}

/// One file of a batch (what a Ray task runs) on `threads` threads: the summary row, as JSON.
#[pyfunction]
fn batch_one(
    py: Python<'_>,
    input: PathBuf,
    output: PathBuf,
    record: PathBuf,
    job_json: &str,
    threads: usize,
) -> PyResult<String> {
    let job = job_of(job_json)?;
    let task = Task {
        input,
        output,
        record,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| value_err(format!("cannot start the worker threads: {e}")))?;
    let row = py.detach(|| pool.install(|| curvlod_batch::run_one(&task, &job)));
    Ok(serde_json::to_string(&row).expect("plain data"))
}

/// The whole batch on this machine, `jobs` threads (what `curvlod batch` runs): the summary as
/// JSON, also written to `out_dir`.
#[pyfunction]
fn batch_local(
    py: Python<'_>,
    inputs: Vec<String>,
    out_dir: PathBuf,
    job_json: &str,
    jobs: usize,
) -> PyResult<String> {
    let job = job_of(job_json)?;
    let summary = py
        .detach(|| -> anyhow::Result<Summary> {
            let started = std::time::Instant::now();
            let tasks = curvlod_batch::plan(&inputs, &out_dir)?;
            let rows = curvlod_batch::run(&tasks, &job, jobs, &|_, _| {})?;
            let summary = Summary::new(&job, jobs, started.elapsed().as_secs_f64(), rows);
            summary.write(&out_dir)?;
            Ok(summary)
        })
        .map_err(py_err)?;
    Ok(serde_json::to_string(&summary).expect("plain data"))
}

/// Writes the summary of rows gathered elsewhere (a Ray batch): the summary as JSON.
#[pyfunction]
fn batch_summary(
    py: Python<'_>,
    out_dir: PathBuf,
    job_json: &str,
    jobs: usize,
    seconds: f64,
    rows_json: Vec<String>,
) -> PyResult<String> {
    let job = job_of(job_json)?;
    let rows = rows_json
        .iter()
        .map(|r| serde_json::from_str(r))
        .collect::<Result<Vec<curvlod_batch::Row>, _>>()
        .map_err(|e| value_err(format!("bad summary row: {e}")))?;
    let summary = Summary::new(&job, jobs, seconds, rows);
    py.detach(|| summary.write(&out_dir)).map_err(py_err)?;
    Ok(serde_json::to_string(&summary).expect("plain data"))
}

#[pymodule]
fn _curvlod(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Collapses>()?;
    m.add_function(wrap_pyfunction!(simplify, m)?)?;
    m.add_function(wrap_pyfunction!(replay, m)?)?;
    m.add_function(wrap_pyfunction!(curvature, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add_function(wrap_pyfunction!(default_job, m)?)?;
    m.add_function(wrap_pyfunction!(lod, m)?)?;
    m.add_function(wrap_pyfunction!(batch_plan, m)?)?;
    m.add_function(wrap_pyfunction!(batch_one, m)?)?;
    m.add_function(wrap_pyfunction!(batch_local, m)?)?;
    m.add_function(wrap_pyfunction!(batch_summary, m)?)?;
    Ok(())
}

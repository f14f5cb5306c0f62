//! nmm from Python: the `nmm` extension module. It wraps what nmm already has (the
//! generated models' registry, the interpreter for model files, the derivative checks, the
//! laws and the simulator) and adds no second implementation of any of them: this file only
//! converts between NumPy arrays and the slices of nmm's dynamic
//! [`Model`](nmm::registry::Model) interface.
//!
//! Every evaluation takes a configuration `q` (1-D, ν_q entries) or a batch of them (2-D,
//! N × ν_q) and returns float64 arrays: one object, or N of them stacked along a first axis,
//! computed in one call with the GIL released.
#![forbid(unsafe_code)]

use std::path::PathBuf;

use numpy::ndarray::{ArrayD, ArrayView2, ArrayView3, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyList};

use nmm::load::Loaded;
use nmm::registry::{Function, Point, Scalar};
use nmm::sim::{Sink, Stepper};

create_exception!(
    nmm,
    ModelError,
    PyValueError,
    "A model file, scenario or law that nmm refuses: the loader's one located line."
);
create_exception!(
    nmm,
    CheckError,
    pyo3::exceptions::PyAssertionError,
    "A derivative or rolling check that failed: the check's located message."
);

type Array<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;
/// A Python argument that becomes numbers (see [`Rows::from_py`]).
type Arg<'a, 'py> = &'a Bound<'py, PyAny>;

/// One argument as rows of `width` numbers: a single point (1-D) or a batch (2-D).
struct Rows {
    data: Vec<f64>,
    rows: usize,
    width: usize,
    batched: bool,
}

impl Rows {
    /// `ob` as rows: float64 arrays (1-D, or C-ordered 2-D) are read in place; anything else
    /// NumPy can turn into float64 numbers (lists, integer, float32, Fortran-ordered or strided
    /// arrays) goes through `numpy.asarray`.
    fn from_py(name: &str, ob: &Bound<'_, PyAny>, width: usize) -> PyResult<Rows> {
        if let Ok(a) = ob.cast::<PyArray1<f64>>() {
            let a = a.readonly();
            if let Ok(s) = a.as_slice() {
                if s.len() != width {
                    return Err(shape_error(name, width, &format!("({},)", s.len())));
                }
                return Rows::finite(name, s.to_vec(), 1, width, false);
            }
        } else if let Ok(a) = ob.cast::<PyArray2<f64>>() {
            let a = a.readonly();
            if let (true, Ok(s)) = (a.is_c_contiguous(), a.as_slice()) {
                let [n, w] = [a.shape()[0], a.shape()[1]];
                if w != width {
                    return Err(shape_error(name, width, &format!("({n}, {w})")));
                }
                return Rows::finite(name, s.to_vec(), n, width, true);
            }
        }
        let a: Array<'_> = ob.extract()?;
        Rows::of(name, &a, width)
    }

    fn finite(name: &str, data: Vec<f64>, rows: usize, width: usize, batched: bool) -> PyResult<Rows> {
        if let Some(i) = data.iter().position(|x| !x.is_finite()) {
            let at = if batched {
                format!("row {}, entry {}", i / width.max(1), i % width.max(1))
            } else {
                format!("entry {i}")
            };
            return Err(PyValueError::new_err(format!("`{name}` has a non-finite value ({at})")));
        }
        Ok(Rows { data, rows, width, batched })
    }

    fn of(name: &str, a: &Array<'_>, width: usize) -> PyResult<Rows> {
        let view = a.as_array();
        let shape = view.shape().to_vec();
        let shown = match shape.as_slice() {
            [n] => format!("({n},)"),
            s => format!("({})", s.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")),
        };
        let (rows, batched) = match shape.as_slice() {
            [w] if *w == width => (1, false),
            [n, w] if *w == width => (*n, true),
            _ => return Err(shape_error(name, width, &shown)),
        };
        let mut data = Vec::new();
        data.try_reserve_exact(rows * width).map_err(|_| PyMemoryError::new_err(format!("`{name}`: {rows} rows")))?;
        data.extend(view.iter().copied());
        Rows::finite(name, data, rows, width, batched)
    }

    /// Zeros for an input every object is evaluated with but this one does not read.
    fn zeros(width: usize) -> Rows {
        Rows { data: vec![0.0; width], rows: 1, width, batched: false }
    }

    /// An input the function does not read: nothing (the model fills in zeros if it needs to).
    fn unread() -> Rows {
        Rows { data: Vec::new(), rows: 1, width: 0, batched: false }
    }

    fn row(&self, i: usize) -> &[f64] {
        let i = if self.batched { i } else { 0 };
        &self.data[i * self.width..(i + 1) * self.width]
    }
}

fn shape_error(name: &str, width: usize, shown: &str) -> PyErr {
    PyValueError::new_err(format!(
        "`{name}` needs {width} numbers (shape ({width},), or (N, {width}) for a batch), got shape {shown}"
    ))
}

/// The number of points of a call: the batched inputs' common N (1 if none is batched).
fn points(args: &[(&str, &Rows)]) -> PyResult<(usize, bool)> {
    let mut n = None;
    for (name, r) in args.iter().filter(|(_, r)| r.batched) {
        match n {
            None => n = Some((name, r.rows)),
            Some((first, m)) if m != r.rows => {
                return Err(PyValueError::new_err(format!("`{first}` has {m} rows but `{name}` has {}", r.rows)))
            }
            _ => {}
        }
    }
    Ok(n.map_or((1, false), |(_, m)| (m, true)))
}

fn value_error(e: String) -> PyErr {
    PyValueError::new_err(e)
}

/// `data` as an array of `shape`, with a leading N axis for a batch; a single scalar as a float.
fn output(py: Python<'_>, data: Vec<f64>, n: usize, batched: bool, shape: &[usize]) -> PyResult<Py<PyAny>> {
    if !batched && shape.is_empty() {
        return Ok(PyFloat::new(py, data.first().copied().unwrap_or(f64::NAN)).into_any().unbind());
    }
    let full: Vec<usize> =
        if batched { std::iter::once(n).chain(shape.iter().copied()).collect() } else { shape.to_vec() };
    let bad = |e: numpy::ndarray::ShapeError| value_error(e.to_string());
    // A single call's few numbers are copied into a fixed-rank array NumPy allocates: cheaper
    // than a dynamic rank or than handing NumPy the Vec.
    if data.len() > 1024 {
        // A batch's results: NumPy takes the Vec as it is, nothing copied.
        return Ok(ArrayD::from_shape_vec(IxDyn(&full), data).map_err(bad)?.into_pyarray(py).into_any().unbind());
    }
    Ok(match *full.as_slice() {
        [_] => PyArray1::from_slice(py, &data).into_any().unbind(),
        [r, c] => PyArray2::from_array(py, &ArrayView2::from_shape((r, c), &data).map_err(bad)?).into_any().unbind(),
        [a, r, c] => {
            PyArray3::from_array(py, &ArrayView3::from_shape((a, r, c), &data).map_err(bad)?).into_any().unbind()
        }
        _ => ArrayD::from_shape_vec(IxDyn(&full), data).map_err(bad)?.into_pyarray(py).into_any().unbind(),
    })
}

/// A robot model: one of nmm's built-in (generated, compiled) models, or a model file loaded
/// into the interpreter. Its methods are the generated functions, by the same names.
#[pyclass(name = "Model", module = "nmm", frozen)]
struct PyModel {
    inner: Loaded,
}

impl PyModel {
    fn model(&self) -> &(dyn nmm::registry::Model + Sync) {
        self.inner.get()
    }

    /// The rows of u_m or u_p a function reads, or zeros if it does not.
    fn input_rows(&self, f: Function, u_m: Option<Arg<'_, '_>>, u_p: Option<Arg<'_, '_>>) -> PyResult<(Rows, Rows)> {
        let d = self.model().dims();
        let (reads_m, reads_p) = f.reads();
        let get = |name: &str, a: Option<Arg<'_, '_>>, width: usize, reads: bool| match (reads, a) {
            (true, Some(a)) => Rows::from_py(name, a, width),
            (true, None) => Err(PyValueError::new_err(format!("`{}` needs `{name}`", f.name()))),
            (false, _) => Ok(Rows::unread()),
        };
        Ok((get("u_m", u_m, d.nm, reads_m)?, get("u_p", u_p, d.mp, reads_p)?))
    }

    fn call(
        &self,
        py: Python<'_>,
        f: Function,
        q: Arg<'_, '_>,
        u_m: Option<Arg<'_, '_>>,
        u_p: Option<Arg<'_, '_>>,
    ) -> PyResult<Py<PyAny>> {
        let d = self.model().dims();
        let q = Rows::from_py("q", q, d.nq)?;
        let (u_m, u_p) = self.input_rows(f, u_m, u_p)?;
        let (n, batched) = points(&[("q", &q), ("u_m", &u_m), ("u_p", &u_p)])?;
        let model = self.model();
        let mut buf = Vec::new();
        if n <= 1 {
            // An empty batch still has a shape: that of the function at q = 0 (and zero inputs:
            // a batched input with no rows has no row 0).
            let zeros = [vec![0.0; d.nq], vec![0.0; u_m.width], vec![0.0; u_p.width]];
            let (q0, um, up) =
                if n == 0 { (&zeros[0][..], &zeros[1][..], &zeros[2][..]) } else { (q.row(0), u_m.row(0), u_p.row(0)) };
            model.evaluate(f, q0, um, up, &mut buf).map_err(value_error)?;
            let shape = f.shape(d, buf.len());
            if n == 0 {
                buf.clear();
            }
            return output(py, buf, n, batched, &shape);
        }
        let data = py.detach(|| -> Result<(Vec<f64>, usize), String> {
            // The first point gives the result's length, so that the rest is reserved at once
            // (and refused, rather than aborting, if it does not fit).
            model.evaluate(f, q.row(0), u_m.row(0), u_p.row(0), &mut buf)?;
            let len = buf.len();
            let mut out = Vec::new();
            out.try_reserve_exact(n * len).map_err(|_| format!("{n} results of {len} numbers do not fit in memory"))?;
            model.evaluate_batch(f, n, &q.data, &u_m.data, &u_p.data, &mut out)?;
            Ok((out, len))
        });
        let (data, len) = data.map_err(value_error)?;
        output(py, data, n, batched, &f.shape(d, len))
    }

    /// A fused function's fields as a dict of arrays (stacked for a batch).
    fn fused(
        &self,
        py: Python<'_>,
        name: &str,
        q: Arg<'_, '_>,
        u_m: Option<Arg<'_, '_>>,
        u_p: Option<Arg<'_, '_>>,
    ) -> PyResult<Py<PyAny>> {
        let d = self.model().dims();
        let q = Rows::from_py("q", q, d.nq)?;
        let needs = name == "acceleration_terms";
        let (u_m, u_p) =
            if needs { self.input_rows(Function::B, u_m, u_p)? } else { (Rows::zeros(d.nm), Rows::zeros(d.mp)) };
        let (n, batched) = points(&[("q", &q), ("u_m", &u_m), ("u_p", &u_p)])?;
        let model = self.model();
        let fields = py.detach(|| -> Result<Vec<(&'static str, Vec<f64>)>, String> {
            let mut fields: Vec<(&'static str, Vec<f64>)> = Vec::new();
            for i in 0..n.max(1) {
                let (qi, um, up) = if n == 0 {
                    (vec![0.0; d.nq], vec![0.0; d.nm], vec![0.0; d.mp])
                } else {
                    (q.row(i).to_vec(), u_m.row(i).to_vec(), u_p.row(i).to_vec())
                };
                let o = model.eval(&Point { q: qi, u_m: um, u_p: up }, Scalar::F64)?;
                let mine = o.fused.into_iter().filter(|(f, _, _)| *f == name);
                if i == 0 {
                    fields = mine.map(|(_, field, v)| (field, if n == 0 { Vec::new() } else { v })).collect();
                } else {
                    for ((_, all), (_, _, v)) in fields.iter_mut().zip(mine) {
                        all.extend(v);
                    }
                }
            }
            Ok(fields)
        });
        let dict = PyDict::new(py);
        for (field, data) in fields.map_err(value_error)? {
            let shape = fused_shape(d, field);
            dict.set_item(field, output(py, data, n, batched, &shape)?)?;
        }
        Ok(dict.into_any().unbind())
    }
}

fn fused_shape(d: nmm::registry::Dims, field: &str) -> Vec<usize> {
    match field {
        "f" | "b" => vec![d.nt],
        "jm" => vec![d.nt, d.nm],
        "jpgp" => vec![d.nt, d.mp],
        "gp" => vec![d.np, d.mp],
        "a_phi" => vec![d.nt, d.nphi],
        "h" | "h_bounded" => vec![],
        _ => vec![d.nq],
    }
}

#[pymethods]
impl PyModel {
    /// Loads and derives a model file (URDF arms included) for the interpreter; a bad file
    /// raises ModelError with the loader's located one-line message.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyModel> {
        let m = nmm::interpret::Interpreted::load(&path).map_err(ModelError::new_err)?;
        Ok(PyModel { inner: Loaded::File(Box::new(m)) })
    }

    /// One of nmm's built-in models (generated code compiled into the package), by name.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<PyModel> {
        Ok(PyModel { inner: Loaded::Builtin(nmm::load::builtin(name).map_err(ModelError::new_err)?) })
    }

    /// The names of the built-in models.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        nmm::models::REGISTRY.iter().map(|e| e.name).collect()
    }

    /// Model name.
    #[getter]
    fn name(&self) -> String {
        self.model().name().to_string()
    }
    /// The model file it was generated or loaded from.
    #[getter]
    fn file(&self) -> String {
        self.model().file().to_string()
    }
    /// Whether this is generated, compiled code (a built-in model) rather than the interpreter.
    #[getter]
    fn generated(&self) -> bool {
        matches!(self.inner, Loaded::Builtin(_))
    }
    /// ν_q, the length of q = (q_m, p, φ).
    #[getter]
    fn nq(&self) -> usize {
        self.model().dims().nq
    }
    /// μ_m, arm joints.
    #[getter]
    fn nm(&self) -> usize {
        self.model().dims().nm
    }
    /// ν_p, base pose coordinates.
    #[getter]
    fn np(&self) -> usize {
        self.model().dims().np
    }
    /// μ_φ, independent steering angles.
    #[getter]
    fn nphi(&self) -> usize {
        self.model().dims().nphi
    }
    /// μ_p, driving inputs.
    #[getter]
    fn mp(&self) -> usize {
        self.model().dims().mp
    }
    /// σ_t, task coordinates.
    #[getter]
    fn nt(&self) -> usize {
        self.model().dims().nt
    }
    /// μ_u = μ_m + μ_p + μ_φ, the length of u = (u_m, u_p, u_φ).
    #[getter]
    fn nu(&self) -> usize {
        self.model().dims().nu()
    }
    /// Names of q in order.
    #[getter]
    fn configuration(&self) -> Vec<String> {
        self.model().configuration().iter().map(|s| s.to_string()).collect()
    }
    /// Names of u in order.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.model().inputs().iter().map(|s| s.to_string()).collect()
    }
    /// Names of the task coordinates.
    #[getter]
    fn task(&self) -> Vec<String> {
        self.model().task().iter().map(|s| s.to_string()).collect()
    }
    /// Units of q (`m`, `rad`; empty where the model does not say).
    #[getter]
    fn configuration_units(&self) -> Vec<String> {
        self.model().configuration_units().iter().map(|s| s.to_string()).collect()
    }
    /// Units of u.
    #[getter]
    fn input_units(&self) -> Vec<String> {
        self.model().input_units().iter().map(|s| s.to_string()).collect()
    }
    /// Units of the task coordinates.
    #[getter]
    fn task_units(&self) -> Vec<String> {
        self.model().task_units().iter().map(|s| s.to_string()).collect()
    }
    /// For a geometric pose task, the index of the first of the three rotation-vector rows.
    #[getter]
    fn rotation(&self) -> Option<usize> {
        self.model().rotation()
    }
    /// Default parameter values, by name.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (k, v) in self.model().params() {
            dict.set_item(k, v)?;
        }
        Ok(dict)
    }

    fn __repr__(&self) -> String {
        let d = self.model().dims();
        format!(
            "nmm.Model({:?}, {}, nq={}, nm={}, mp={}, nphi={}, nt={})",
            self.model().name(),
            if self.generated() { "generated" } else { "interpreted" },
            d.nq,
            d.nm,
            d.mp,
            d.nphi,
            d.nt
        )
    }

    /// t = f(q): (σ_t,), or (N, σ_t).
    fn f(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::F, q, None, None)
    }
    /// J_m = ∂f/∂q_m: (σ_t, μ_m).
    fn jm(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::Jm, q, None, None)
    }
    /// J_p = ∂f/∂p: (σ_t, ν_p).
    fn jp(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::Jp, q, None, None)
    }
    /// G_p(q), the base's input matrix: (ν_p, μ_p).
    fn gp(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::Gp, q, None, None)
    }
    /// J̄ = (J_m  J_p G_p): (σ_t, μ_m + μ_p).
    fn jbar(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::Jbar, q, None, None)
    }
    /// ∂G_p/∂φ_i for each steering angle: (μ_φ, ν_p, μ_p).
    fn dgp_dphi(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::DgpDphi, q, None, None)
    }
    /// A(q, u_p) of ẗ = A w + b: (σ_t, μ_u).
    fn a(&self, py: Python<'_>, q: Arg<'_, '_>, u_p: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::A, q, None, Some(u_p))
    }
    /// b(q, u_m, u_p) of ẗ = A w + b: (σ_t,).
    fn b(&self, py: Python<'_>, q: Arg<'_, '_>, u_m: Arg<'_, '_>, u_p: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::B, q, Some(u_m), Some(u_p))
    }
    /// H = sqrt(det J̄ J̄ᵀ): a float, or (N,).
    fn h(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::H, q, None, None)
    }
    /// ∇_q H: (ν_q,).
    fn grad_h(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::GradH, q, None, None)
    }
    /// The bounded manipulability H̃ (G_p's columns scaled to unit length): a float, or (N,).
    fn h_bounded(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::HBounded, q, None, None)
    }
    /// ∇_q H̃: (ν_q,).
    fn grad_h_bounded(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::GradHBounded, q, None, None)
    }
    /// Each wheel's orientation w.r.t. the body under u_p: (wheels,).
    fn wheel_angles(&self, py: Python<'_>, q: Arg<'_, '_>, u_p: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::WheelAngles, q, None, Some(u_p))
    }
    /// Each wheel's rolling speed under u_p: (wheels,).
    fn wheel_speeds(&self, py: Python<'_>, q: Arg<'_, '_>, u_p: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.call(py, Function::WheelSpeeds, q, None, Some(u_p))
    }
    /// The base's wheels: {"wheels", "kinds", "gamma", "castors", "castor_angles",
    /// "castor_geometry", "delta_m", "delta_s", "has_rates", "wheel_list"}.
    fn wheel_info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let w = self.model().wheel_info();
        let dict = PyDict::new(py);
        dict.set_item("wheels", w.wheels)?;
        dict.set_item("kinds", w.kinds)?;
        dict.set_item("gamma", w.gamma)?;
        dict.set_item("castors", w.castors)?;
        dict.set_item("castor_angles", w.castor_angles)?;
        dict.set_item("castor_geometry", w.castor_geometry.iter().map(|g| g.to_vec()).collect::<Vec<_>>())?;
        dict.set_item("delta_m", w.delta.0)?;
        dict.set_item("delta_s", w.delta.1)?;
        dict.set_item("has_rates", w.has_rates)?;
        dict.set_item("wheel_list", w.wheel_list)?;
        Ok(dict)
    }
    /// Every motor's command: {"angles", "speeds", "rates" (None without the radii),
    /// "steering_rates", "castor_rates", "castor_speeds", "singularity"}, each stacked for a
    /// batch; u_phi, u_p_dot (read by wheels that follow the motion) and psi (the castors'
    /// angles) default to zeros.
    #[pyo3(signature = (q, u_p, u_phi = None, u_p_dot = None, psi = None))]
    fn wheel_commands(
        &self,
        py: Python<'_>,
        q: Arg<'_, '_>,
        u_p: Arg<'_, '_>,
        u_phi: Option<Arg<'_, '_>>,
        u_p_dot: Option<Arg<'_, '_>>,
        psi: Option<Arg<'_, '_>>,
    ) -> PyResult<Py<PyAny>> {
        let model = self.model();
        let d = model.dims();
        let info = model.wheel_info();
        let (nw, nc) = (info.wheels.len(), info.castors.len());
        let opt = |name: &str, a: Option<Arg<'_, '_>>, width: usize| match a {
            Some(a) => Rows::from_py(name, a, width),
            None => Ok(Rows::zeros(width)),
        };
        let q = Rows::from_py("q", q, d.nq)?;
        let u_p = Rows::from_py("u_p", u_p, d.mp)?;
        let (u_phi, u_p_dot, psi) =
            (opt("u_phi", u_phi, d.nphi)?, opt("u_p_dot", u_p_dot, d.mp)?, opt("psi", psi, nc)?);
        let (n, batched) =
            points(&[("q", &q), ("u_p", &u_p), ("u_phi", &u_phi), ("u_p_dot", &u_p_dot), ("psi", &psi)])?;
        let columns = py.detach(|| -> Result<Vec<Vec<f64>>, String> {
            let mut out = vec![Vec::new(); 7];
            for i in 0..n {
                let w = nmm::registry::WheelInputs {
                    u_phi: u_phi.row(i).to_vec(),
                    u_p_dot: u_p_dot.row(i).to_vec(),
                    psi: psi.row(i).to_vec(),
                };
                let c = model.wheel_commands(q.row(i), u_p.row(i), &w)?;
                out[0].extend(c.angles);
                out[1].extend(c.speeds);
                out[2].extend(c.rates.unwrap_or_default());
                out[3].extend(c.steering_rates);
                out[4].extend(c.castor_rates);
                out[5].extend(c.castor_speeds);
                out[6].push(c.singularity);
            }
            Ok(out)
        });
        let mut columns = columns.map_err(value_error)?.into_iter();
        let dict = PyDict::new(py);
        let shapes: [(&str, Vec<usize>); 7] = [
            ("angles", vec![nw]),
            ("speeds", vec![nw]),
            ("rates", vec![nw]),
            ("steering_rates", vec![nw]),
            ("castor_rates", vec![nc]),
            ("castor_speeds", vec![nc]),
            ("singularity", vec![]),
        ];
        for (field, shape) in shapes {
            let data = columns.next().unwrap_or_default();
            if field == "rates" && !info.has_rates {
                dict.set_item(field, py.None())?;
                continue;
            }
            dict.set_item(field, output(py, data, n, batched, &shape)?)?;
        }
        Ok(dict.into_any().unbind())
    }
    /// Law (5)'s terms in one pass: {"f", "jm", "jpgp"}.
    fn velocity_terms(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.fused(py, "velocity_terms", q, None, None)
    }
    /// Law (8)'s terms in one pass: {"f", "jm", "jpgp", "gp", "h", "grad_h"}.
    fn gradient_terms(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.fused(py, "gradient_terms", q, None, None)
    }
    /// Law (8)'s terms with H̃: {"f", "jm", "jpgp", "gp", "h_bounded", "grad_h_bounded"}.
    fn bounded_gradient_terms(&self, py: Python<'_>, q: Arg<'_, '_>) -> PyResult<Py<PyAny>> {
        self.fused(py, "bounded_gradient_terms", q, None, None)
    }
    /// Law (10)'s terms in one pass: {"f", "jm", "jpgp", "a_phi", "b"}.
    fn acceleration_terms(
        &self,
        py: Python<'_>,
        q: Arg<'_, '_>,
        u_m: Arg<'_, '_>,
        u_p: Arg<'_, '_>,
    ) -> PyResult<Py<PyAny>> {
        self.fused(py, "acceleration_terms", q, Some(u_m), Some(u_p))
    }

    /// Runs every derivative and rolling check of `nmm check` at `points` random
    /// configurations; returns one dict per check ({"check", "skipped", "worst"}) or raises
    /// CheckError with the check's located message.
    #[pyo3(signature = (points = 500))]
    fn check<'py>(&self, py: Python<'py>, points: usize) -> PyResult<Bound<'py, PyList>> {
        // As `nmm check --points`: a check of no configuration would pass having checked nothing.
        if !(1..=100_000).contains(&points) {
            return Err(PyValueError::new_err(format!("`points` must be between 1 and 100000, got {points}")));
        }
        let config = nmm::check::Config { points, ..nmm::check::Config::default() };
        let model = self.model();
        let reports = py.detach(|| {
            nmm::check::Check::ALL.iter().map(|&c| nmm::check::run(model, c, &config)).collect::<Result<Vec<_>, _>>()
        });
        let list = PyList::empty(py);
        for r in reports.map_err(CheckError::new_err)? {
            let dict = PyDict::new(py);
            dict.set_item("check", r.check.name())?;
            dict.set_item("skipped", r.skipped)?;
            let worst = PyDict::new(py);
            for w in &r.worst {
                worst.set_item(w.object, w.error)?;
            }
            dict.set_item("worst", worst)?;
            list.append(dict)?;
        }
        Ok(list)
    }
}

/// What one step of a law commands.
#[pyclass(name = "Command", module = "nmm", frozen, get_all)]
struct PyCommand {
    /// u = (u_m, u_p, u_φ) to apply (as the actuators deliver it under actuator limits).
    u: Py<PyAny>,
    /// u_m, arm joint velocities.
    u_m: Py<PyAny>,
    /// u_p, driving velocities.
    u_p: Py<PyAny>,
    /// u_φ, steering rates.
    u_phi: Py<PyAny>,
    /// t = f(q) at the given q.
    task: Py<PyAny>,
    /// The task error t_d − t (for a geometric pose, the rotation vector of R_d Rᵀ).
    error: Py<PyAny>,
    /// Whether the step failed (non-finite input or command): u is zero, the robot stopped.
    failed: bool,
    /// The smallest singular value the inversion saw (NaN after a failed step).
    sigma_min: f64,
    /// Whether the singularity filter acted.
    filtered: bool,
    /// Inputs the limited law saturated.
    saturated: u32,
    /// Inputs the actuators clamped.
    clamped: u32,
    /// The limited law's task scale (1 otherwise).
    scale: f64,
}

#[pymethods]
impl PyCommand {
    fn __repr__(&self) -> String {
        // Python's spelling of the flag, as the attribute reads back.
        let failed = if self.failed { "True" } else { "False" };
        format!("nmm.Command(u={}, failed={failed})", self.u)
    }
}

/// One of the paper's laws on a model, stepped by hand: `law.step(q, t, t_dot, t_ddot, dt)`
/// at the configuration you measure returns the Command to apply; law (10)'s integrated
/// inputs are kept between steps.
#[pyclass(name = "Law", module = "nmm")]
struct PyLaw {
    // A Python object may be reached from any thread; its steps take turns.
    stepper: std::sync::Mutex<Box<dyn Stepper>>,
    dims: nmm::registry::Dims,
}

fn json_of(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<String> {
    let _ = py;
    Ok(json_value(value, "")?.to_string())
}

/// A law or scenario dict as JSON: dicts, lists and tuples, strings, booleans, None, Python and
/// NumPy numbers, NumPy arrays (as nested lists). A value JSON cannot hold (NaN, ±∞, an
/// integer beyond 2^64, any other object) raises ModelError naming its field.
fn json_value(ob: &Bound<'_, PyAny>, path: &str) -> PyResult<serde_json::Value> {
    use pyo3::types::{PyBool, PyInt, PyString, PyTuple};
    let at = |what: String| {
        let field = if path.is_empty() { "the value".to_string() } else { format!("`{path}`") };
        ModelError::new_err(format!("{field}: {what}"))
    };
    if ob.is_none() {
        return Ok(serde_json::Value::Null);
    }
    if let Ok(b) = ob.cast::<PyBool>() {
        return Ok(serde_json::Value::Bool(b.is_true()));
    }
    if let Ok(s) = ob.cast::<PyString>() {
        return Ok(serde_json::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = ob.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                at(format!(
                    "a key that is not a string ({})",
                    k.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
                ))
            })?;
            let inner = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
            map.insert(key, json_value(&v, &inner)?);
        }
        return Ok(serde_json::Value::Object(map));
    }
    if ob.cast::<PyList>().is_ok() || ob.cast::<PyTuple>().is_ok() {
        let items: Vec<Bound<'_, PyAny>> = ob.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, v)| json_value(v, &format!("{path}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(serde_json::Value::Array);
    }
    if let Ok(i) = ob.cast::<PyInt>() {
        if let Ok(v) = i.extract::<i64>() {
            return Ok(serde_json::Value::from(v));
        }
        if let Ok(v) = i.extract::<u64>() {
            return Ok(serde_json::Value::from(v));
        }
        return Err(at(format!("the integer {} is too large", i)));
    }
    // NumPy arrays and scalars (and anything else with `tolist`, as NumPy's have).
    if ob.hasattr("tolist")? && ob.cast::<PyFloat>().is_err() {
        let plain = ob.call_method0("tolist")?;
        if !plain.is(ob) {
            return json_value(&plain, path);
        }
    }
    if let Ok(x) = ob.extract::<f64>() {
        return serde_json::Number::from_f64(x)
            .map(serde_json::Value::Number)
            .ok_or_else(|| at(format!("{x} is not a number a scenario or law can take")));
    }
    Err(at(format!(
        "{} is not a JSON value",
        ob.get_type().name().map_or_else(|_| "this object".to_string(), |n| n.to_string())
    )))
}

impl PyLaw {
    fn with(py: Python<'_>, model: &PyModel, spec: &Bound<'_, PyDict>) -> PyResult<PyLaw> {
        let m = model.model();
        let text = json_of(py, spec.as_any())?;
        let spec = nmm::scenario::parse_control("law", &text, &nmm::load::info(m))
            .map_err(|e| ModelError::new_err(e.to_string()))?;
        let stepper = m.stepper(&spec).map_err(ModelError::new_err)?;
        Ok(PyLaw { stepper: std::sync::Mutex::new(stepper), dims: m.dims() })
    }
}

fn spec<'py>(
    py: Python<'py>,
    law: Bound<'py, PyDict>,
    filter: Option<Bound<'py, PyAny>>,
    limits: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = PyDict::new(py);
    spec.set_item("law", law)?;
    match filter {
        Some(f) => spec.set_item("filter", f)?,
        None => {
            let f = PyDict::new(py);
            f.set_item("kind", "filtering")?;
            f.set_item("epsilon", 0.2)?;
            f.set_item("lambda_max", 0.2)?;
            spec.set_item("filter", f)?;
        }
    }
    if let Some(l) = limits {
        spec.set_item("limits", l)?;
    }
    Ok(spec)
}

#[pymethods]
impl PyLaw {
    /// A law from a dict in the scenario file's terms: {"law": {...}, "filter": {...},
    /// "limits": ...}; refused with ModelError and the scenario parser's message.
    #[new]
    fn new(py: Python<'_>, model: &PyModel, spec: Bound<'_, PyDict>) -> PyResult<PyLaw> {
        PyLaw::with(py, model, &spec)
    }

    /// Law (5) with gain F (a number or σ_t numbers). `filter=None` is filtering with
    /// ε = λ_max = 0.2; `limits=None` is no limits.
    #[staticmethod]
    #[pyo3(signature = (model, gain, filter = None, limits = None))]
    fn pseudoinverse<'py>(
        py: Python<'py>,
        model: &PyModel,
        gain: Bound<'py, PyAny>,
        filter: Option<Bound<'py, PyAny>>,
        limits: Option<Bound<'py, PyAny>>,
    ) -> PyResult<PyLaw> {
        let law = PyDict::new(py);
        law.set_item("kind", "pseudoinverse")?;
        law.set_item("gain", gain)?;
        PyLaw::with(py, model, &spec(py, law, filter, limits)?)
    }

    /// Law (8) with gain F and step size α; `line_search` is a dict as in a scenario file.
    /// `filter=None` is filtering with ε = λ_max = 0.2; `limits=None` is no limits.
    #[staticmethod]
    #[pyo3(signature = (model, gain, alpha, line_search = None, bounded = false, filter = None, limits = None))]
    #[allow(clippy::too_many_arguments)]
    fn gradient<'py>(
        py: Python<'py>,
        model: &PyModel,
        gain: Bound<'py, PyAny>,
        alpha: f64,
        line_search: Option<Bound<'py, PyAny>>,
        bounded: bool,
        filter: Option<Bound<'py, PyAny>>,
        limits: Option<Bound<'py, PyAny>>,
    ) -> PyResult<PyLaw> {
        let law = PyDict::new(py);
        law.set_item("kind", "gradient")?;
        law.set_item("gain", gain)?;
        law.set_item("alpha", alpha)?;
        if let Some(l) = line_search {
            law.set_item("line_search", l)?;
        }
        if bounded {
            law.set_item("measure", "bounded")?;
        }
        PyLaw::with(py, model, &spec(py, law, filter, limits)?)
    }

    /// Law (10)+(11) with F_P, F_D, D_m, D_p (numbers, or one per task coordinate / input).
    /// `dm=None` and `dp=None` are 1; `filter=None` is filtering with ε = λ_max = 0.2;
    /// `limits=None` is no limits.
    #[staticmethod]
    #[pyo3(signature = (model, kp, kd, dm = None, dp = None, filter = None, limits = None))]
    #[allow(clippy::too_many_arguments)]
    fn dynamic<'py>(
        py: Python<'py>,
        model: &PyModel,
        kp: Bound<'py, PyAny>,
        kd: Bound<'py, PyAny>,
        dm: Option<Bound<'py, PyAny>>,
        dp: Option<Bound<'py, PyAny>>,
        filter: Option<Bound<'py, PyAny>>,
        limits: Option<Bound<'py, PyAny>>,
    ) -> PyResult<PyLaw> {
        let law = PyDict::new(py);
        law.set_item("kind", "dynamic")?;
        law.set_item("kp", kp)?;
        law.set_item("kd", kd)?;
        law.set_item("dm", dm.map_or_else(|| 1.0f64.into_pyobject(py).map(|x| x.into_any()), Ok)?)?;
        law.set_item("dp", dp.map_or_else(|| 1.0f64.into_pyobject(py).map(|x| x.into_any()), Ok)?)?;
        PyLaw::with(py, model, &spec(py, law, filter, limits)?)
    }

    /// One control period of `dt` s at configuration q towards t_d (with ṫ_d and ẗ_d, zero
    /// if not given). Wrong lengths or a non-finite q or t_d raise ValueError; a step the law
    /// cannot take returns a Command with `failed` set and zero inputs.
    #[pyo3(signature = (q, t, t_dot = None, t_ddot = None, dt = 0.001))]
    fn step(
        &mut self,
        py: Python<'_>,
        q: Arg<'_, '_>,
        t: Arg<'_, '_>,
        t_dot: Option<Arg<'_, '_>>,
        t_ddot: Option<Arg<'_, '_>>,
        dt: f64,
    ) -> PyResult<PyCommand> {
        let d = self.dims;
        let one = |name: &str, a: Arg<'_, '_>, width: usize| -> PyResult<Vec<f64>> {
            let r = Rows::from_py(name, a, width)?;
            if r.batched {
                return Err(PyValueError::new_err(format!("`{name}`: a law steps one configuration at a time")));
            }
            Ok(r.data)
        };
        let q = one("q", q, d.nq)?;
        let t = one("t", t, d.nt)?;
        let t_dot = t_dot.map(|a| one("t_dot", a, d.nt)).transpose()?.unwrap_or(vec![0.0; d.nt]);
        let t_ddot = t_ddot.map(|a| one("t_ddot", a, d.nt)).transpose()?.unwrap_or(vec![0.0; d.nt]);
        nmm::sim::check_step(d, &q, [&t, &t_dot, &t_ddot], dt).map_err(value_error)?;
        let stepper = self.stepper.get_mut().unwrap_or_else(std::sync::PoisonError::into_inner);
        let s = stepper.step(&q, &t, &t_dot, &t_ddot, dt);
        let arr = |v: &[f64]| v.to_vec().into_pyarray(py).into_any().unbind();
        Ok(PyCommand {
            u: arr(&s.u),
            u_m: arr(&s.u[..d.nm]),
            u_p: arr(&s.u[d.nm..d.nm + d.mp]),
            u_phi: arr(&s.u[d.nm + d.mp..]),
            task: arr(&s.task),
            error: arr(&s.error),
            failed: s.failed,
            sigma_min: s.sigma_min,
            filtered: s.filtered,
            saturated: s.saturated,
            clamped: s.clamped,
            scale: s.scale,
        })
    }
}

/// A finished run: `log` maps each `log.csv` column to a 1-D array, `summary` is what
/// `summary.json` holds.
#[pyclass(name = "Run", module = "nmm", frozen, get_all)]
struct PyRun {
    /// Column name → 1-D float64 array, one entry per logged step.
    log: Py<PyDict>,
    /// The run's summary, as `nmm run` writes it to summary.json.
    summary: Py<PyAny>,
}

/// Every row in memory by column, and the summary as `nmm run` makes it.
struct Collect {
    columns: Vec<String>,
    data: Vec<Vec<f64>>,
    summary: nmm::summary::Summarizer,
}

impl Sink for Collect {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        self.columns = columns.to_vec();
        self.data = vec![Vec::new(); columns.len()];
        self.summary.columns(columns)
    }
    fn row(&mut self, row: &[f64]) -> Result<(), String> {
        for (c, x) in self.data.iter_mut().zip(row) {
            c.push(*x);
        }
        self.summary.row(row)
    }
}

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let json = py.import("json")?;
    json.call_method1("loads", (v.to_string(),))
}

/// Runs a scenario, given as a file path or as a dict in the scenario file's format (a model
/// file it names is then relative to the current folder), as `nmm run` does; nothing is
/// written. A bad scenario raises ModelError with the parser's located message.
#[pyfunction]
fn run(py: Python<'_>, scenario: Bound<'_, PyAny>) -> PyResult<PyRun> {
    let loaded = if let Ok(dict) = scenario.cast::<PyDict>() {
        let text = json_of(py, dict.as_any())?;
        nmm::load::scenario("scenario", &text, std::path::Path::new("."))
    } else {
        let path: PathBuf = scenario.extract()?;
        nmm::load::scenario_file(&path)
    }
    .map_err(ModelError::new_err)?;
    let m = loaded.model.get();
    m.can_simulate(Scalar::F64).map_err(ModelError::new_err)?;
    let d = m.dims();
    let inputs = m.inputs();
    let mut sink =
        Collect { columns: Vec::new(), data: Vec::new(), summary: nmm::summary::Summarizer::new(&inputs, d.nm, d.mp) };
    let s = &loaded.scenario;
    py.detach(|| m.simulate(s, Scalar::F64, &mut sink)).map_err(|e| ModelError::new_err(format!("{}: {e}", s.name)))?;
    let Collect { columns, data, summary } = sink;
    let log = PyDict::new(py);
    for (name, column) in columns.into_iter().zip(data) {
        log.set_item(name, column.into_pyarray(py))?;
    }
    let summary = nmm::load::summary_json(&summary.finish(), &loaded);
    Ok(PyRun { log: log.unbind(), summary: json_to_py(py, &summary)?.unbind() })
}

/// nmm: generated kinematic controllers for nonholonomic mobile manipulators with steering
/// wheels. `Model.builtin(name)` / `Model.load(path)`, their objects as NumPy arrays (a 2-D q
/// is a batch), `Law` stepped by hand, `run(scenario)`.
#[pymodule]
#[pyo3(name = "nmm")]
fn nmm_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_class::<PyLaw>()?;
    m.add_class::<PyCommand>()?;
    m.add_class::<PyRun>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("CheckError", m.py().get_type::<CheckError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

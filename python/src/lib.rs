//! `bodygen._bodygen`: the compiled half of the Python package. Every
//! function here is a thin wrapper over the `bodygen` library crate: it
//! converts arguments, calls the library with the GIL released, and hands
//! back numpy arrays, plain columns (which `bodygen/__init__.py` turns into
//! pandas tables) or library objects. The library's errors become
//! `bodygen.BodygenError` (or `ValueError` for a bad argument, `OSError`
//! for a file), with the library's message: file, line, what to do. The
//! long calls (plans, inference, runs, the command line) answer Ctrl-C
//! ([`interruptible`]).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bodygen::batch::{Backend, Controlled, CostWeights, Runner};
use bodygen::dynamics::{Data, kinematics, step};
use bodygen::error::Error;
use bodygen::gpu::context::{AdapterRequest, GpuContext, describe};
use bodygen::inference::{
    BodyGen, BodyGenConfig, Observer, StopPosterior, check_stops, split_models,
};
use bodygen::interrupt::Interrupt;
use bodygen::model::Model;
use bodygen::planner::{
    PlanConfig, Planner, Tempo, ValueChoice, best_of_restarts, closest_approach,
};
use bodygen::recording::{JOINTS, Recording};
use bodygen::scene::Scene;
use glam::DVec3;
use numpy::{
    IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

create_exception!(
    _bodygen,
    BodygenError,
    PyRuntimeError,
    "An error of the bodygen library: its message says what, where, and what to do."
);

/// The library's error as a Python exception of the matching kind.
fn py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::Usage(_) | Error::Invalid(_) => PyValueError::new_err(message),
        Error::Io { .. } => PyOSError::new_err(message),
        _ => BodygenError::new_err(message),
    }
}

/// Runs `job` on a thread of its own while this one waits without the GIL,
/// looking at Python's signals every 50 ms. With the GIL released for the
/// whole call, Python would see Ctrl-C only once the job ended (an
/// experiment's run: an hour); here KeyboardInterrupt stops the job at its
/// next check ([`bodygen::interrupt`]: before a trial, after a plan's
/// executed control), and is raised with what the job says it left (a run:
/// how many trials are finished, and `resume=True`). Another exception a
/// signal handler raises stops the job the same way and is raised as it is.
fn interruptible<T: Send>(
    py: Python<'_>,
    job: impl FnOnce() -> Result<T, Error> + Send,
) -> PyResult<T> {
    /// Marks the job ended and wakes the waiting thread, also if it panics.
    struct Ended(Arc<AtomicBool>, std::thread::Thread);
    impl Drop for Ended {
        fn drop(&mut self) {
            self.0.store(true, Ordering::SeqCst);
            self.1.unpark();
        }
    }
    let token = Interrupt::new();
    let ended = Arc::new(AtomicBool::new(false));
    std::thread::scope(|scope| {
        let worker = {
            let (token, ended) = (token.clone(), Ended(ended.clone(), std::thread::current()));
            scope.spawn(move || {
                let _ended = ended;
                token.watch(job)
            })
        };
        let mut signal = None;
        while !ended.load(Ordering::SeqCst) {
            py.detach(|| std::thread::park_timeout(Duration::from_millis(50)));
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                token.request();
                signal = Some(e);
            }
        }
        let outcome = worker
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        match (signal, outcome) {
            (None, outcome) => outcome.map_err(py_err),
            (Some(e), Err(Error::Interrupted(message)))
                if e.is_instance_of::<PyKeyboardInterrupt>(py) =>
            {
                Err(PyKeyboardInterrupt::new_err(message))
            }
            (Some(e), _) => Err(e),
        }
    })
}

/// The device every call shares, opened on first use (the best adapter, or
/// the one `WGPU_ADAPTER_NAME` / `WGPU_BACKEND` name).
static DEVICE: Mutex<Option<Arc<GpuContext>>> = Mutex::new(None);

fn device() -> Result<Arc<GpuContext>, Error> {
    let mut slot = DEVICE.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(ctx) = slot.as_ref() {
        return Ok(ctx.clone());
    }
    let ctx = Arc::new(GpuContext::new(&AdapterRequest::default())?);
    *slot = Some(ctx.clone());
    Ok(ctx)
}

/// The adapter the package's device work runs on, described (opens it).
#[pyfunction]
fn adapter(py: Python<'_>) -> PyResult<String> {
    py.detach(|| device().map(|ctx| describe(&ctx.info)))
        .map_err(py_err)
}

/// A model for the rollouts: the library's model and, per contacts setting,
/// its runner (kernel compiled once, on the first GPU batch).
#[pyclass(module = "bodygen", name = "Model", frozen)]
struct PyModel {
    model: Arc<Model>,
    runners: Mutex<[Option<Runner>; 2]>,
    /// Where it was loaded from, which is what a pickle keeps.
    source: Source,
}

/// What a model or scene was made from: a pickle holds this and loads it
/// again (a kernel or device is nothing a pickle can carry, and the files
/// are the model's definition).
#[derive(Clone, Debug)]
enum Source {
    /// `Model.from_mjcf(path)`, the path made absolute.
    Mjcf(PathBuf),
    /// `Scene(environment, actor).model`.
    Scene(Origin),
}

/// A scene's arguments: built-in names as given, paths made absolute (so a
/// pickle loads the same files from another working directory).
#[derive(Clone, Debug)]
struct Origin {
    environment: String,
    actor: String,
}

impl Origin {
    fn new(environment: PathBuf, actor: PathBuf) -> Origin {
        let named = |p: PathBuf| {
            let p = if p.is_file() {
                std::path::absolute(&p).unwrap_or(p)
            } else {
                p
            };
            p.to_string_lossy().into_owned()
        };
        Origin {
            environment: named(environment),
            actor: named(actor),
        }
    }
}

impl PyModel {
    fn new(model: Model, source: Source) -> PyModel {
        PyModel {
            model: Arc::new(model),
            runners: Mutex::new([None, None]),
            source,
        }
    }
}

fn names<'a>(items: impl Iterator<Item = &'a String>) -> Vec<String> {
    items.cloned().collect()
}

#[pymethods]
impl PyModel {
    /// Loads an MJCF file.
    #[staticmethod]
    fn from_mjcf(py: Python<'_>, path: PathBuf) -> PyResult<PyModel> {
        let model = py.detach(|| bodygen::mjcf::load(&path)).map_err(py_err)?;
        let path = std::path::absolute(&path).unwrap_or(path);
        Ok(PyModel::new(model, Source::Mjcf(path)))
    }

    /// Pickled as what it was loaded from (`Model.from_mjcf(path)`, or
    /// `Scene(environment, actor).model`), loaded again on unpickling.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        match &self.source {
            Source::Mjcf(path) => Ok((
                py.get_type::<PyModel>().getattr("from_mjcf")?,
                PyTuple::new(py, [path.clone()])?,
            )),
            Source::Scene(origin) => {
                let scene = py
                    .get_type::<PyScene>()
                    .call1((&origin.environment, &origin.actor))?;
                Ok((
                    py.import("builtins")?.getattr("getattr")?,
                    PyTuple::new(py, [scene, "model".into_pyobject(py)?.into_any()])?,
                ))
            }
        }
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }
    /// Degrees of freedom (one per joint).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }
    /// Actuators.
    #[getter]
    fn nu(&self) -> usize {
        self.model.nu()
    }
    /// The physics step, s.
    #[getter]
    fn timestep(&self) -> f64 {
        self.model.options.timestep
    }
    /// The joints' names, in the order of a state's entries.
    #[getter]
    fn joints(&self) -> Vec<String> {
        names(self.model.joints.iter().map(|j| &j.name))
    }
    /// The actuators' names, in the order of a control's entries.
    #[getter]
    fn actuators(&self) -> Vec<String> {
        names(self.model.actuators.iter().map(|a| &a.name))
    }
    /// The sites' names, in the order of `simulate`'s `site_xpos`.
    #[getter]
    fn sites(&self) -> Vec<String> {
        names(self.model.sites.iter().map(|s| &s.name))
    }
    /// The bodies' names, the world first.
    #[getter]
    fn bodies(&self) -> Vec<String> {
        names(self.model.bodies.iter().map(|b| &b.name))
    }
    /// What the MJCF loader ignored or changed, in words.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.clone()
    }
    /// The initial state: nv positions (each joint at its `ref`), then nv zero velocities.
    #[getter]
    fn initial_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let d = Data::new(&self.model);
        d.qpos
            .iter()
            .chain(&d.qvel)
            .copied()
            .collect::<Vec<f64>>()
            .into_pyarray(py)
    }
    /// Each actuator's control range (low, high); ±inf where unlimited.
    #[getter]
    fn ctrlrange<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .model
            .actuators
            .iter()
            .flat_map(|a| {
                let (lo, hi) = a.ctrlrange.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                [lo, hi]
            })
            .collect();
        flat.into_pyarray(py).reshape([self.model.nu(), 2])
    }
    fn __repr__(&self) -> String {
        format!(
            "Model({:?}: {} joints, {} actuators, {} sites)",
            self.model.name,
            self.model.nv(),
            self.model.nu(),
            self.model.sites.len()
        )
    }
}

/// An actor placed in an environment, with its 18 targets.
#[pyclass(module = "bodygen", name = "Scene", frozen)]
struct PyScene {
    scene: Arc<Scene>,
    model: Py<PyModel>,
    origin: Origin,
}

#[pymethods]
impl PyScene {
    /// `environment` and `actor`: built-in names (standing, sitting,
    /// obstacle; male, female, …) or MJCF paths.
    #[new]
    #[pyo3(signature = (environment = PathBuf::from("standing"), actor = PathBuf::from("male")))]
    fn new(py: Python<'_>, environment: PathBuf, actor: PathBuf) -> PyResult<PyScene> {
        let origin = Origin::new(environment, actor);
        let scene = py
            .detach(|| Scene::load(&origin.environment, &origin.actor))
            .map_err(py_err)?;
        let model = Py::new(
            py,
            PyModel::new(scene.model.clone(), Source::Scene(origin.clone())),
        )?;
        Ok(PyScene {
            scene: Arc::new(scene),
            model,
            origin,
        })
    }
    /// Pickled as `Scene(environment, actor)`, loaded again on unpickling.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        Ok((
            py.get_type::<PyScene>().into_any(),
            (self.origin.environment.clone(), self.origin.actor.clone()),
        ))
    }
    /// The environment's name.
    #[getter]
    fn environment(&self) -> String {
        self.scene.environment.clone()
    }
    /// The actor's name.
    #[getter]
    fn actor(&self) -> String {
        self.scene.actor.clone()
    }
    /// The composed model (actor and world).
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<PyModel> {
        self.model.clone_ref(py)
    }
    /// Target positions, (18, 3), m; row i is target i + 1.
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .scene
            .targets
            .iter()
            .flat_map(|t| t.to_array())
            .collect();
        flat.into_pyarray(py).reshape([self.scene.targets.len(), 3])
    }
    /// Where the wrist ends a reach to target `i` (1–18), m.
    fn reach_point<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        target_ids(&self.scene, Some(vec![i]))?;
        Ok(self
            .scene
            .reach_point_of(i)
            .to_array()
            .to_vec()
            .into_pyarray(py))
    }
    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {:?}: {} targets)",
            self.scene.environment,
            self.scene.actor,
            self.scene.targets.len()
        )
    }
}

/// Target ids, checked (all 18 when None).
fn target_ids(scene: &Scene, ids: Option<Vec<usize>>) -> PyResult<Vec<usize>> {
    let n = scene.targets.len();
    let ids = ids.unwrap_or_else(|| (1..=n).collect());
    if let Some(bad) = ids.iter().find(|&&t| !(1..=n).contains(&t)) {
        return Err(PyValueError::new_err(format!(
            "target {bad} does not exist: targets are 1 to {n}"
        )));
    }
    Ok(ids)
}

/// Steps `model` with `ctrl` (steps × actuators) on the f64 CPU reference
/// from `initial_state` (default: the model's); every state, time 0 included.
#[pyfunction]
#[pyo3(signature = (model, ctrl, initial_state = None))]
fn simulate<'py>(
    py: Python<'py>,
    model: &PyModel,
    ctrl: PyReadonlyArray2<'py, f64>,
    initial_state: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model.model.clone();
    let (nv, nu) = (m.nv(), m.nu());
    let shape = ctrl.shape().to_vec();
    if shape[1] != nu {
        return Err(PyValueError::new_err(format!(
            "ctrl: expected shape (steps, {nu}) for {nu} actuators, given {shape:?}"
        )));
    }
    let steps = shape[0];
    if steps > MAX_SIMULATE_STEPS {
        return Err(PyValueError::new_err(format!(
            "ctrl: {steps} steps; simulate takes at most {MAX_SIMULATE_STEPS} (every state is kept: use rollout for long or many runs)"
        )));
    }
    let controls = ctrl.as_slice()?.to_vec();
    let start = initial_state
        .map(|s| s.as_slice().map(<[f64]>::to_vec))
        .transpose()?;
    if let Some(s) = &start
        && s.len() != 2 * nv
    {
        return Err(PyValueError::new_err(format!(
            "initial_state: expected shape ({},) (nv {nv} positions, then velocities), given ({},)",
            2 * nv,
            s.len()
        )));
    }
    let not_finite = |name: &str, values: &[f64], width: usize| {
        values.iter().position(|x| !x.is_finite()).map(|i| {
            PyValueError::new_err(format!(
                "{name}: row {}, entry {} is {}",
                i / width.max(1),
                i % width.max(1),
                values[i]
            ))
        })
    };
    if let Some(e) = not_finite("ctrl", &controls, nu) {
        return Err(e);
    }
    if let Some(e) = start
        .as_deref()
        .and_then(|s| not_finite("initial_state", s, 2 * nv))
    {
        return Err(e);
    }
    let sites = m.sites.len();
    let run = move || -> Result<[Vec<f64>; 4], Error> {
        let mut d = Data::new(&m);
        if let Some(s) = start {
            d.qpos.copy_from_slice(&s[..nv]);
            d.qvel.copy_from_slice(&s[nv..]);
            kinematics(&m, &mut d);
        }
        let (mut time, mut qpos, mut qvel, mut site) = (vec![], vec![], vec![], vec![]);
        let mut keep = |d: &Data| {
            time.push(d.time);
            qpos.extend(&d.qpos);
            qvel.extend(&d.qvel);
            site.extend(d.site_xpos.iter().flat_map(|p| p.to_array()));
        };
        keep(&d);
        for k in 0..steps {
            d.ctrl.copy_from_slice(&controls[k * nu..(k + 1) * nu]);
            step(&m, &mut d)?;
            keep(&d);
        }
        Ok([time, qpos, qvel, site])
    };
    let [time, qpos, qvel, site] = py.detach(run).map_err(py_err)?;
    let out = PyDict::new(py);
    let n = steps + 1;
    out.set_item("time", time.into_pyarray(py))?;
    out.set_item("qpos", qpos.into_pyarray(py).reshape([n, nv])?)?;
    out.set_item("qvel", qvel.into_pyarray(py).reshape([n, nv])?)?;
    out.set_item("site_xpos", site.into_pyarray(py).reshape([n, sites, 3])?)?;
    Ok(out)
}

/// Most steps `simulate` takes: it keeps every state (at 2 ms, 2000 s).
const MAX_SIMULATE_STEPS: usize = 1_000_000;

/// Rollouts of given controls from given start states (see `bodygen.rollout`).
#[pyfunction]
#[pyo3(signature = (model, initial_state, control, backend, contacts, goal, weights, speed_weight, wrists))]
#[allow(clippy::too_many_arguments)]
fn rollout<'py>(
    py: Python<'py>,
    model: &PyModel,
    initial_state: PyReadonlyArray2<'py, f64>,
    control: PyReadonlyArray3<'py, f64>,
    backend: &str,
    contacts: bool,
    goal: [f64; 3],
    weights: [f32; 4],
    speed_weight: f32,
    wrists: bool,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let backend = Backend::named(backend).map_err(py_err)?;
    let (rollouts, horizon) = (control.shape()[0], control.shape()[1]);
    if initial_state.shape()[0] != rollouts {
        return Err(PyValueError::new_err(format!(
            "initial_state has {} rows and control {rollouts}: give one start state per rollout",
            initial_state.shape()[0]
        )));
    }
    let (starts, controls) = (initial_state.as_slice()?, control.as_slice()?);
    let nv = model.model.nv();
    let batch = Controlled {
        starts,
        controls,
        rollouts,
        horizon,
        goal: DVec3::from_array(goal),
        weights: CostWeights {
            weights,
            speed: speed_weight,
        },
        record_wrists: wrists,
    };
    let runners = &model.runners;
    let base = &model.model;
    let out = py
        .detach(|| -> Result<_, Error> {
            let ctx = match backend {
                Backend::Gpu => Some(device()?),
                _ => None,
            };
            let mut slots = runners.lock().unwrap_or_else(|p| p.into_inner());
            let slot = &mut slots[usize::from(contacts)];
            if slot.is_none() {
                let mut m = (**base).clone();
                m.options.contact = m.options.contact && contacts;
                *slot = Some(Runner::new(&m)?);
            }
            let runner = slot.as_mut().expect("made just above");
            runner.run(ctx.as_deref(), backend, &batch)
        })
        .map_err(py_err)?;
    let state = out.finals.into_pyarray(py).reshape([rollouts, 2 * nv])?;
    let wrists = if wrists {
        out.wrists
            .into_pyarray(py)
            .reshape([rollouts, horizon, 2, 3])?
            .into_any()
    } else {
        py.None().into_bound(py)
    };
    let cost = match out.costs {
        Some(c) => c.into_pyarray(py).into_any(),
        None => py.None().into_bound(py),
    };
    pyo3::types::PyTuple::new(py, [state.into_any(), cost, wrists])
}

/// The planner's settings: PlanConfig's defaults with `overrides` (its field
/// names; `lambda_` for `lambda`).
fn plan_config(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<PlanConfig> {
    let mut c = PlanConfig::default();
    let (mut tempo, mut tempo_lead): (Option<f32>, Option<f32>) = (None, None);
    if let Some(o) = overrides {
        for (key, value) in o.iter() {
            let key: String = key.extract()?;
            match key.as_str() {
                "samples" => c.samples = value.extract()?,
                "horizon" => c.horizon = value.extract()?,
                "iterations" => c.iterations = value.extract()?,
                "control_skip" => c.control_skip = value.extract()?,
                "executed" => c.executed = value.extract()?,
                "seed" => c.seed = value.extract()?,
                "noise" => c.noise = value.extract()?,
                "platform_noise" => c.platform_noise = value.extract()?,
                "lambda_" => c.lambda = value.extract()?,
                "relative_lambda" => c.relative_lambda = value.extract()?,
                "antithetic" => c.antithetic = value.extract()?,
                "noise_knots" => c.noise_knots = value.extract()?,
                "weights" => c.weights = value.extract()?,
                "speed_weight" => c.speed_weight = value.extract()?,
                "value_weight" => c.value_weight = value.extract()?,
                "tempo" => tempo = value.extract()?,
                "tempo_lead" => tempo_lead = value.extract()?,
                other => {
                    return Err(PyValueError::new_err(format!(
                        "plan: no setting \"{other}\"; the settings are samples, horizon, iterations, \
                         control_skip, executed, seed, noise, platform_noise, lambda_, relative_lambda, \
                         antithetic, noise_knots, weights, speed_weight, value_weight, tempo, tempo_lead"
                    )));
                }
            }
        }
    }
    c.tempo = match (tempo, tempo_lead) {
        (Some(scale), lead) => Some(Tempo {
            scale,
            lead: lead.unwrap_or(Tempo::default().lead),
        }),
        (None, Some(_)) => {
            return Err(PyValueError::new_err(
                "plan: tempo_lead without tempo (the scale of the reach's duration)",
            ));
        }
        (None, None) => None,
    };
    c.check().map_err(py_err)?;
    Ok(c)
}

/// An f32 setting as the decimal it was written as (0.3, not 0.30000001192092896).
fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// The planner's default settings, by the names `plan` takes.
#[pyfunction]
fn plan_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let c = PlanConfig::default();
    let d = PyDict::new(py);
    d.set_item("samples", c.samples)?;
    d.set_item("horizon", c.horizon)?;
    d.set_item("iterations", c.iterations)?;
    d.set_item("control_skip", c.control_skip)?;
    d.set_item("executed", c.executed)?;
    d.set_item("seed", c.seed)?;
    d.set_item("noise", c.noise)?;
    d.set_item("platform_noise", c.platform_noise)?;
    d.set_item("lambda_", decimal(c.lambda))?;
    d.set_item("relative_lambda", c.relative_lambda.map(decimal))?;
    d.set_item("antithetic", c.antithetic)?;
    d.set_item("noise_knots", c.noise_knots)?;
    d.set_item("weights", c.weights.map(decimal).to_vec())?;
    d.set_item("speed_weight", decimal(c.speed_weight))?;
    d.set_item("value_weight", decimal(c.value_weight))?;
    d.set_item("tempo", c.tempo.map(|t| decimal(t.scale)))?;
    d.set_item("tempo_lead", decimal(Tempo::default().lead))?;
    Ok(d)
}

/// Planned reaches from the scene's neutral start (or `initial_state`) to
/// `targets`: the cheapest of `restarts` runs each, as columns of the
/// wrist paths (those of `bodygen plan`'s CSV) and each reach's closest approach.
#[pyfunction]
#[pyo3(signature = (scene, targets, config, restarts, value, initial_state = None))]
fn plan<'py>(
    py: Python<'py>,
    scene: &PyScene,
    targets: Option<Vec<usize>>,
    config: Option<&Bound<'py, PyDict>>,
    restarts: u32,
    value: &str,
    initial_state: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let s = scene.scene.clone();
    let ids = target_ids(&s, targets)?;
    let config = plan_config(config)?;
    if restarts == 0 {
        return Err(PyValueError::new_err("restarts must be at least 1"));
    }
    let nv = s.model.nv();
    let start = initial_state
        .map(|x| x.as_slice().map(<[f64]>::to_vec))
        .transpose()?;
    if let Some(x) = &start
        && x.len() != 2 * nv
    {
        return Err(PyValueError::new_err(format!(
            "initial_state: expected shape ({},), given ({},)",
            2 * nv,
            x.len()
        )));
    }
    let value = value.to_string();
    let run = move || -> Result<_, Error> {
        let mut d = Data::new(&s.model);
        if let Some(x) = start {
            d.qpos.copy_from_slice(&x[..nv]);
            d.qvel.copy_from_slice(&x[nv..]);
        }
        kinematics(&s.model, &mut d);
        let (value, _) = ValueChoice::parse(&value).resolve(&s)?;
        let ctx = device()?;
        let planner = Planner::for_scene(&ctx, &s, &config, value.as_ref())?;
        let starts: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
        let goals: Vec<[f32; 4]> = (0..restarts)
            .flat_map(|_| ids.iter())
            .map(|&i| s.reach_point_of(i).as_vec3().extend(0.0).to_array())
            .collect();
        let plan = planner.plan(&ctx, &starts, &goals, &config)?;
        let kept = best_of_restarts(&plan, ids.len());
        let dt = s.model.options.timestep * f64::from(config.control_skip.max(1));
        let mut rows: (Vec<usize>, Vec<usize>, Vec<f64>, Vec<[f64; 6]>) = Default::default();
        let mut reaches: (Vec<usize>, Vec<f64>, Vec<f64>) = Default::default();
        for (&pair, &id) in kept.iter().zip(&ids) {
            for step in 0..plan.executed {
                let w = &plan.wrists[(pair * plan.executed + step) * 6..][..6];
                rows.0.push(id);
                rows.1.push(step + 1);
                rows.2.push((step + 1) as f64 * dt);
                rows.3.push(std::array::from_fn(|i| f64::from(w[i])));
            }
            let reach = closest_approach(&plan, pair, s.reach_point_of(id));
            reaches.0.push(id);
            reaches.1.push(reach.distance);
            reaches.2.push(reach.at as f64 * dt);
        }
        Ok((rows, reaches))
    };
    let ((target, step, time, wrists), (ids, distance, at)) = interruptible(py, run)?;
    let paths = PyDict::new(py);
    paths.set_item("target", target.into_pyarray(py))?;
    paths.set_item("step", step.into_pyarray(py))?;
    paths.set_item("time", time.into_pyarray(py))?;
    for (i, name) in [
        "wrist_r.x",
        "wrist_r.y",
        "wrist_r.z",
        "wrist_l.x",
        "wrist_l.y",
        "wrist_l.z",
    ]
    .iter()
    .enumerate()
    {
        let column: Vec<f64> = wrists.iter().map(|w| w[i]).collect();
        paths.set_item(*name, column.into_pyarray(py))?;
    }
    let summary = PyDict::new(py);
    summary.set_item("target", ids.into_pyarray(py))?;
    summary.set_item("closest", distance.into_pyarray(py))?;
    summary.set_item("at", at.into_pyarray(py))?;
    Ok((paths, summary))
}

/// A recording of one body: 19 keypoints per frame.
#[pyclass(module = "bodygen", name = "Recording", frozen)]
struct PyRecording {
    recording: Arc<Recording>,
}

#[pymethods]
impl PyRecording {
    /// Where it was read from.
    #[getter]
    fn source(&self) -> PathBuf {
        self.recording.source.clone()
    }
    /// The keypoints' names, in the order of the arrays' second axis.
    #[getter]
    fn joints(&self) -> Vec<&'static str> {
        JOINTS.to_vec()
    }
    /// Each frame's time, s.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = self.recording.frames.iter().map(|f| f.time).collect();
        t.into_pyarray(py)
    }
    /// Each frame's number.
    #[getter]
    fn frame_numbers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let n: Vec<u64> = self.recording.frames.iter().map(|f| f.index).collect();
        n.into_pyarray(py)
    }
    /// Keypoint positions, (frames, 19, 3), m; NaN where missing.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        let flat: Vec<f64> = self
            .recording
            .frames
            .iter()
            .flat_map(|f| f.joints.iter())
            .flat_map(|k| k.map_or([f64::NAN; 3], |k| k.position.to_array()))
            .collect();
        flat.into_pyarray(py)
            .reshape([self.recording.frames.len(), JOINTS.len(), 3])
    }
    /// Keypoint confidences, (frames, 19); NaN where missing.
    #[getter]
    fn confidence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .recording
            .frames
            .iter()
            .flat_map(|f| f.joints.iter())
            .map(|k| k.map_or(f64::NAN, |k| k.confidence))
            .collect();
        flat.into_pyarray(py)
            .reshape([self.recording.frames.len(), JOINTS.len()])
    }
    /// Seconds from the first frame to the last.
    #[getter]
    fn duration(&self) -> f64 {
        self.recording.duration()
    }
    /// What is missing, in words (as `bodygen infer` says it).
    fn report(&self) -> String {
        self.recording.report().to_string()
    }
    /// Writes the compact CSV (`frame,time,<joint>.x,…`).
    fn write_compact(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| self.recording.write_compact(&path))
            .map_err(py_err)
    }
    /// Writes a Panoptic folder of body3DScene_*.json files.
    fn write_panoptic(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| self.recording.write_panoptic(&dir))
            .map_err(py_err)
    }
    fn __len__(&self) -> usize {
        self.recording.frames.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Recording({}: {} frames, {:.2} s)",
            self.recording.source.display(),
            self.recording.frames.len(),
            self.recording.duration()
        )
    }
}

/// Reads a Panoptic folder or a compact CSV (`body`: the Panoptic body id).
#[pyfunction]
#[pyo3(signature = (path, body = None))]
fn read_recording(py: Python<'_>, path: PathBuf, body: Option<i64>) -> PyResult<PyRecording> {
    let recording = py.detach(|| Recording::load(&path, body)).map_err(py_err)?;
    Ok(PyRecording {
        recording: Arc::new(recording),
    })
}

/// One synthetic reach of the scene's actor to `target`: the recording and
/// the truth behind it (hand, goal, joint positions, wrists).
#[pyfunction]
#[pyo3(signature = (scene, target, seed, noise, hand))]
fn synth<'py>(
    py: Python<'py>,
    scene: &PyScene,
    target: usize,
    seed: u64,
    noise: f64,
    hand: &str,
) -> PyResult<Bound<'py, PyDict>> {
    use bodygen::synth::{Hand, SynthOptions, synthesize};
    let hand = match hand {
        "auto" => Hand::Auto,
        "left" => Hand::Left,
        "right" => Hand::Right,
        other => {
            return Err(PyValueError::new_err(format!(
                "hand \"{other}\": give auto, left or right"
            )));
        }
    };
    let s = scene.scene.clone();
    let options = SynthOptions { hand, seed, noise };
    let trial = py
        .detach(|| synthesize(&s, target, &options))
        .map_err(py_err)?;
    let frames = trial.qpos.len();
    let nv = s.model.nv();
    let out = PyDict::new(py);
    out.set_item("target", trial.target)?;
    out.set_item(
        "hand",
        match trial.hand {
            Hand::Left => "left",
            _ => "right",
        },
    )?;
    out.set_item("goal", trial.goal.to_array().to_vec().into_pyarray(py))?;
    out.set_item(
        "qpos",
        trial.qpos.concat().into_pyarray(py).reshape([frames, nv])?,
    )?;
    // The library keeps (left, right); the package hands out (right, left),
    // the order of rollout's and plan's wrists.
    let wrists: Vec<f64> = trial
        .wrists
        .iter()
        .flat_map(|[left, right]| [right.to_array(), left.to_array()])
        .flatten()
        .collect();
    out.set_item("wrists", wrists.into_pyarray(py).reshape([frames, 2, 3])?)?;
    out.set_item(
        "recording",
        Py::new(
            py,
            PyRecording {
                recording: Arc::new(trial.recording),
            },
        )?,
    )?;
    Ok(out)
}

/// Posteriors of `models` at `stops` (fractions of the recording), as the
/// columns of `bodygen infer`'s CSV.
#[pyfunction]
fn infer<'py>(
    py: Python<'py>,
    scene: &PyScene,
    recording: &PyRecording,
    models: Vec<String>,
    stops: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    check_stops(&stops).map_err(py_err)?;
    let (s, rec) = (scene.scene.clone(), recording.recording.clone());
    let run = move || -> Result<Vec<StopPosterior>, Error> {
        let (heuristics, with_bodygen) = split_models(&models)?;
        let fit = bodygen::ik::fit(&s.model, &rec, &bodygen::ik::IkOptions::default())?;
        let config = BodyGenConfig::default();
        let ctx = if with_bodygen { Some(device()?) } else { None };
        let planner = match &ctx {
            Some(ctx) => Some(Planner::with_value_choice(
                ctx,
                &s,
                &config.plan,
                &config.value,
            )?),
            None => None,
        };
        let bodygen = ctx
            .as_deref()
            .zip(planner.as_ref())
            .map(|(ctx, planner)| BodyGen {
                config: config.clone(),
                ctx,
                planner,
            });
        let observer = Observer::of_scene(&s, heuristics, bodygen)?;
        Ok(observer.at_stops(&fit, &stops)?.rows)
    };
    let rows = interruptible(py, run)?;
    let column = |f: fn(&StopPosterior) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let ids = |f: fn(&StopPosterior) -> usize| rows.iter().map(f).collect::<Vec<usize>>();
    let out = PyDict::new(py);
    out.set_item("stop", column(|r| r.stop).into_pyarray(py))?;
    out.set_item("frame", ids(|r| r.frame).into_pyarray(py))?;
    out.set_item("time", column(|r| r.time).into_pyarray(py))?;
    let models: Vec<&str> = rows.iter().map(|r| r.model.as_str()).collect();
    out.set_item("model", PyList::new(py, models)?)?;
    out.set_item("target", ids(|r| r.target).into_pyarray(py))?;
    out.set_item("probability", column(|r| r.probability).into_pyarray(py))?;
    Ok(out)
}

/// Runs `bodygen <args>` in this process (every subcommand: synth
/// --experiment, observers, merge, report, …), its messages on stderr.
#[pyfunction]
fn cli(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    interruptible(py, || bodygen::cli::run_args(args))
}

/// Runs an experiment (or one shard of it) over a folder of recordings and
/// writes its tables; returns what was computed.
#[pyfunction]
#[pyo3(signature = (experiment, recordings, out, shard, progress, models, resume, adapter))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    experiment: &str,
    recordings: PathBuf,
    out: PathBuf,
    shard: &str,
    progress: bool,
    models: Vec<String>,
    resume: bool,
    adapter: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    use bodygen::experiment::Experiment;
    use bodygen::experiment::run::{RunOptions, RunSettings, Shard, run};
    let experiment = experiment.to_string();
    let shard = shard.to_string();
    let job = move || -> Result<_, Error> {
        let exp = Experiment::load(&experiment)?;
        let options = RunOptions {
            recordings,
            out: out.clone(),
            resume,
            shard: Shard::parse(&shard)?,
            adapter,
            models: models.iter().map(|m| m.trim().to_string()).collect(),
            progress,
        };
        let report = run(&exp, &options)?;
        let settings = RunSettings::new(&exp, &options.models);
        let tables = bodygen::report::results::write_tables(&out, &settings)?;
        let trend = bodygen::report::trend::describe(&exp, &tables.steps);
        Ok((report, trend, tables.calibration))
    };
    let (report, trend, calibration) = interruptible(py, job)?;
    let d = PyDict::new(py);
    d.set_item("computed", report.computed)?;
    d.set_item("skipped", report.skipped)?;
    d.set_item("dropped", report.dropped)?;
    d.set_item("seconds", report.seconds)?;
    d.set_item("trend", trend)?;
    // Each model's temperature and where BodyGen leads at them (two trials or more).
    match &calibration {
        Some(c) => {
            let temperatures = PyDict::new(py);
            for t in &c.temperatures {
                temperatures.set_item(&t.model, t.all)?;
            }
            d.set_item("temperatures", temperatures)?;
            d.set_item("calibration", bodygen::report::calibration::describe(c))?;
        }
        None => {
            d.set_item("temperatures", py.None())?;
            d.set_item("calibration", py.None())?;
        }
    }
    Ok(d)
}

/// Checks that `dir` is a results folder of `bodygen run` (its settings and
/// every trial file), and names its tables: (name, path) pairs.
#[pyfunction]
fn results_tables(py: Python<'_>, dir: PathBuf) -> PyResult<Vec<(String, PathBuf)>> {
    use bodygen::experiment::run::read_settings;
    py.detach(|| -> Result<_, Error> {
        let settings = read_settings(&dir)?;
        bodygen::report::results::check_tables_current(&dir, &settings)?;
        let mut tables = Vec::new();
        for name in [
            "posteriors",
            "summary",
            "steps",
            "targets",
            "versus",
            "calibrated",
            "calibrated-versus",
            "evidence",
        ] {
            let path = dir.join(format!("{name}.csv"));
            if path.is_file() {
                tables.push((name.to_string(), path));
            }
        }
        Ok(tables)
    })
    .map_err(py_err)
}

/// Fits every model of the results folders `results` (one run, or runs of
/// one experiment made apart) to the answers in `responses` (a CSV), writes the
/// fit's tables (`pointwise.csv` among them) to `out`, and returns the
/// bootstrap draws for model comparison: per model, β and ε (draws ×
/// subjects) and each answer's log-likelihood (draws × answers).
#[pyfunction]
#[pyo3(signature = (results, responses, truth, out, bootstrap, seed, draws))]
#[allow(clippy::too_many_arguments)]
fn fit<'py>(
    py: Python<'py>,
    results: Vec<PathBuf>,
    responses: PathBuf,
    truth: Option<PathBuf>,
    out: PathBuf,
    bootstrap: usize,
    seed: u64,
    draws: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use bodygen::fit::analysis::{FitOptions, analyse_files};
    use bodygen::fit::pointwise;
    let job = move || -> Result<_, Error> {
        let options = FitOptions { bootstrap, seed };
        let (stimuli, answers, report) =
            analyse_files(&results, &responses, truth.as_deref(), &options)?;
        bodygen::report::fit::write_fit(&out, &stimuli, &answers, &report)?;
        let draws = pointwise::draws(&stimuli, &answers, &report, draws, seed)?;
        Ok((answers.subjects, answers.observations.len(), draws))
    };
    let (subjects, answers, draws) = py.detach(job).map_err(py_err)?;
    let out = PyDict::new(py);
    out.set_item("subjects", subjects)?;
    let models = PyDict::new(py);
    for d in draws {
        let n = d.log_likelihood.len();
        let per = PyDict::new(py);
        let s = d.beta.first().map_or(0, Vec::len);
        per.set_item("beta", d.beta.concat().into_pyarray(py).reshape([n, s])?)?;
        per.set_item("lapse", d.lapse.concat().into_pyarray(py).reshape([n, s])?)?;
        per.set_item(
            "log_likelihood",
            d.log_likelihood
                .concat()
                .into_pyarray(py)
                .reshape([n, answers])?,
        )?;
        models.set_item(d.family.name(), per)?;
    }
    out.set_item("draws", models)?;
    Ok(out)
}

/// The compiled module.
#[pymodule]
fn _bodygen(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BodygenError", m.py().get_type::<BodygenError>())?;
    m.add_class::<PyModel>()?;
    m.add_class::<PyScene>()?;
    m.add_class::<PyRecording>()?;
    m.add_class::<stream::PyStream>()?;
    m.add_function(wrap_pyfunction!(adapter, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(rollout, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(read_recording, m)?)?;
    m.add_function(wrap_pyfunction!(synth, m)?)?;
    m.add_function(wrap_pyfunction!(infer, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(results_tables, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

mod stream;

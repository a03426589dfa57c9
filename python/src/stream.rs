//! `bodygen.Stream`: the library's live stream of posteriors, one frame at a
//! time. BodyGen's windows are planned as soon as a frame completes them
//! (synchronously, as `bodygen stream --sync` does). The heuristics'
//! answers equal `bodygen infer`'s at every frame; BodyGen's equal it at the
//! frames where a window ends (between, `infer` also counts the open
//! window's frames: docs/streaming.md).

use std::sync::{Arc, Mutex};

use bodygen::error::Error;
use bodygen::gpu::context::GpuContext;
use bodygen::inference::{BodyGen, BodyGenConfig, Observer, WarmStarts, split_models};
use bodygen::planner::Planner;
use bodygen::scene::Scene;
use bodygen::stream::{Stream, StreamOptions, parse_frame};
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::{PyScene, device, py_err};

/// What the stream borrows: the scene and, for BodyGen, the device and planner.
struct Owner {
    scene: Scene,
    planning: Option<(Arc<GpuContext>, Planner, BodyGenConfig)>,
}

/// The stream, and the observer that plans its BodyGen windows.
struct Live<'a> {
    stream: Stream<'a>,
    planner: Option<Observer<'a>>,
    /// What each window length's last planned window left for the next.
    warm: WarmStarts,
}

self_cell::self_cell!(
    struct Cell {
        owner: Owner,
        #[not_covariant]
        dependent: Live,
    }
);

#[pyclass(module = "bodygen", name = "Stream", frozen)]
pub(crate) struct PyStream {
    cell: Mutex<Cell>,
}

#[pymethods]
impl PyStream {
    /// A stream over `scene` running `models` (distance, linh, paramh, bodygen).
    #[new]
    #[pyo3(signature = (scene, models = vec!["distance".to_string(), "linh".to_string(), "paramh".to_string()]))]
    fn new(py: Python<'_>, scene: &PyScene, models: Vec<String>) -> PyResult<PyStream> {
        let scene = (*scene.scene).clone();
        let cell = py
            .detach(move || -> Result<Cell, Error> {
                let (heuristics, with_bodygen) = split_models(&models)?;
                let planning = if with_bodygen {
                    let config = BodyGenConfig::default();
                    let ctx = device()?;
                    let planner =
                        Planner::with_value_choice(&ctx, &scene, &config.plan, &config.value)?;
                    Some((ctx, planner, config))
                } else {
                    None
                };
                let bodygen = planning.as_ref().map(|(_, _, c)| c.clone());
                Cell::try_new(Owner { scene, planning }, |o| -> Result<Live, Error> {
                    let stream = Stream::new(
                        &o.scene,
                        StreamOptions {
                            heuristics,
                            bodygen,
                        },
                    )?;
                    let planner = match &o.planning {
                        Some((ctx, planner, config)) => Some(Observer::of_scene(
                            &o.scene,
                            Vec::new(),
                            Some(BodyGen {
                                config: config.clone(),
                                ctx,
                                planner,
                            }),
                        )?),
                        None => None,
                    };
                    Ok(Live {
                        stream,
                        planner,
                        warm: WarmStarts::default(),
                    })
                })
            })
            .map_err(py_err)?;
        Ok(PyStream {
            cell: Mutex::new(cell),
        })
    }

    /// Takes one frame, given as a line of `bodygen stream`'s input (JSON:
    /// `{"time": s, "joints": {"neck": [x, y, z, confidence], …}}`), and
    /// returns every model's posterior after it: probabilities of targets
    /// 1–18, or None while too few frames have arrived.
    fn push_line<'py>(&self, py: Python<'py>, line: &str) -> PyResult<Bound<'py, PyDict>> {
        let frame = parse_frame(line).map_err(|e| PyValueError::new_err(format!("frame: {e}")))?;
        let cell = &self.cell;
        let posteriors = py
            .detach(|| -> Result<_, Error> {
                let mut cell = cell.lock().unwrap_or_else(|p| p.into_inner());
                cell.with_dependent_mut(|_, live| -> Result<_, Error> {
                    let jobs = live
                        .stream
                        .push(&frame)
                        .map_err(|e| Error::Invalid(format!("frame at {} s: {e}", frame.time)))?;
                    if let Some(observer) = &live.planner {
                        for job in &jobs {
                            let rows =
                                observer.plan_window(&job.window, job.index, &mut live.warm)?;
                            live.stream.add_evidence(&rows);
                        }
                    }
                    Ok(live.stream.posteriors())
                })
            })
            .map_err(py_err)?;
        let out = PyDict::new(py);
        for p in posteriors {
            match p.probabilities {
                Some(v) => out.set_item(p.model, v.into_pyarray(py))?,
                None => out.set_item(p.model, py.None())?,
            }
        }
        Ok(out)
    }

    /// Frames taken so far.
    #[getter]
    fn frames(&self) -> usize {
        let mut cell = self.cell.lock().unwrap_or_else(|p| p.into_inner());
        cell.with_dependent_mut(|_, live| live.stream.frames())
    }
}

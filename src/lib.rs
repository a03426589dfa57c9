//! bodygen: infers which object a person is reaching for from the 3D motion
//! of their body, by simulating their body planning a reach to every
//! candidate target and comparing the simulated reaches with the observed one
//! (the BodyGen model), beside three heuristic rivals.
//!
//! Data flow and layers (docs/design.md, checked by `kernels-tests/layers.rs`):
//! [`mjcf`] loads bodies and scenes → [`model::Model`] → [`dynamics`] (the f64
//! CPU reference) and the GPU kernels ([`gpu`]); [`scene`] composes an actor
//! with an environment and its 18 targets; [`planner`] plans reaches on the
//! device; an [`inference::Observer`] turns a fitted recording ([`recording`],
//! [`ik`]) into every model's posterior, for [`experiment`], [`stream`] and
//! [`fit`]; [`report`] writes the tables and figures, [`cli`] the commands.
#![forbid(unsafe_code)]

pub mod adam;
pub mod batch;
pub mod bench;
pub mod cli;
pub mod dtw;
pub mod dynamics;
pub mod error;
pub mod experiment;
pub mod fit;
pub mod gpu;
pub mod heuristics;
pub mod ik;
pub mod inference;
pub mod interrupt;
pub mod io;
pub mod mjcf;
pub mod model;
pub mod planner;
pub mod recording;
pub mod report;
pub mod scene;
pub mod stats;
pub mod stream;
pub mod synth;
pub mod train;
pub mod trajectory;
pub mod value;

pub use error::{Error, Result};

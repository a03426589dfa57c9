//! Tables and figures for people, from the types below: scene layouts,
//! posteriors over a reach, an experiment's results folder, a fit's tables,
//! the throughput sweep. Tables go through [`table`] (the `csv` crate),
//! figures through [`chart`] (the `svg` crate, one look per model).

pub mod agreement;
pub mod calibration;
pub mod chart;
pub mod fit;
pub mod html;
pub mod posterior_view;
pub mod results;
pub mod scene_view;
pub mod summary;
pub mod table;
pub mod throughput;
pub mod trend;

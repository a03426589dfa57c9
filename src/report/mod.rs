//! Pictures and tables for people to check: scene layouts now, posteriors and
//! experiment summaries later.

pub mod chart;
pub mod fit;
pub mod html;
pub mod posterior_view;
pub mod results;
pub mod scene_view;
pub mod summary;
pub mod throughput;
pub mod trend;

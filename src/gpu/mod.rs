//! The GPU side: adapter and device ([`context`]), the WGSL kernels and their
//! validation ([`shaders`]), the host mirrors of their structs ([`layout`]),
//! the rollout kernel's host ([`rollout`]) and its CPU mirror ([`mirror`]).
//!
//! Data flow: [`crate::model::Model`] → [`layout::GpuModel`] → `shaders/rollout.wgsl`
//! → per-rollout costs, wrist paths and final states.

pub mod context;
pub mod layout;
pub mod mirror;
pub mod rollout;
pub mod shaders;
pub mod specialize;

//! The GPU side: adapter and device ([`context`]), the WGSL kernels and their
//! validation ([`shaders`]), the host mirrors of their structs ([`layout`]),
//! the kernels' hosts ([`rollout`], [`mppi`]) with the binding and read-back
//! helpers they share ([`buffers`]), and the kernels' CPU mirrors ([`mirror`]);
//! for a roofline, each kernel's floating-point operations counted from its
//! code ([`flops`]) and the device's measured arithmetic peak ([`peak`]).
//!
//! Data flow: [`crate::model::Model`] → [`layout::GpuModel`] → `shaders/rollout.wgsl`
//! → per-rollout costs, wrist paths and final states → `shaders/mppi.wgsl` →
//! the planner's nominal controls.

pub mod buffers;
pub mod context;
pub mod flops;
pub mod layout;
pub mod mirror;
pub mod mppi;
pub mod peak;
pub mod rollout;
pub mod shaders;
pub mod specialize;

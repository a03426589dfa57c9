//! CPU mirrors of the WGSL kernels, in f32 and shaped like the shaders (same
//! functions, same names, same order of operations), so that the two read side
//! by side and `kernels-tests/` can compare them on the same inputs.

pub mod math;
pub mod mppi;
pub mod rollout;
pub mod value;

//! Fitting the models to observers' answers (the paper's "Model Fitting"):
//! a results folder's stimuli as costs per model ([`stimuli`]), answers read
//! and checked ([`responses`]), maximum-likelihood fits with Nelder–Mead and
//! Adam ([`mle`]), synthetic observers ([`observers`]) and the
//! cross-validated analysis `bodygen fit` writes ([`analysis`]), and each
//! answer's log-likelihood for model comparison by LOO ([`pointwise`]).
//!
//! Data flow: `bodygen run` results → stimuli → (answers from people, or from
//! [`observers`]) → fits → tables and figures → `bodygen report`.

pub mod analysis;
pub mod mle;
pub mod observers;
pub mod pointwise;
pub mod responses;
pub mod stimuli;

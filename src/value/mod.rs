//! The value ensemble of the planner (POLO, Lowrey et al. 2018): five MLPs
//! (features → 64 tanh → 64 tanh → 1) that each estimate the cost still to
//! come after a rollout's horizon, from the state reached and the goal. The
//! rollout kernel adds their combination (`shaders/shared/value.wgsl`) to each
//! rollout's summed cost, so a short horizon plans as if it saw further.
//!
//! Features ([`features`]): the joint positions (rad or m), velocities (rad/s
//! or m/s), each wrist less the goal (m) and the goal (m), in that order;
//! `2·nv + 9` numbers. The network sees them standardised by the training
//! set's mean and standard deviation and predicts the standardised cost;
//! [`ValueEnsemble::pack`] folds both scalings into the first and last
//! layers, so the kernel works on raw features and raw costs.
//!
//! The value is `baseline × d + members`, `d` the nearer wrist's distance to
//! the goal: the baseline is what the covered controls would cost were the
//! wrist to stay put, and the members learn the difference.
//!
//! Combination: the members' mean when `kappa ≤ 0`, else POLO's optimistic
//! soft minimum `−κ·log(mean exp(−V_m/κ))` (for costs, optimism is a lower
//! value). The shipped weights use the mean: the planner here infers what a
//! person would do rather than explores.
//!
//! Files are safetensors (`scenes/values/<actor>-<environment>.safetensors`)
//! with tensors `member<m>.{w1,b1,w2,b2,w3,b3}`, `feature_mean`,
//! `feature_std`, `target_mean`, `target_std`, and metadata saying what they
//! were trained for ([`ValueMeta`]).

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;
use safetensors::tensor::{Dtype, TensorView};

use crate::error::Error;

/// Units per hidden layer.
pub const HIDDEN: usize = 64;
/// Members of a shipped ensemble.
pub const MEMBERS: usize = 5;
/// The most members the kernel combines.
pub const MAX_MEMBERS: usize = 8;

/// Features for `nv` joints.
pub fn feature_count(nv: usize) -> usize {
    2 * nv + 9
}

/// The value's features of a state (see the module docs).
pub fn features(
    qpos: &[f64],
    qvel: &[f64],
    wrist_r: DVec3,
    wrist_l: DVec3,
    goal: DVec3,
) -> Vec<f32> {
    let mut x: Vec<f32> = qpos.iter().chain(qvel).map(|&v| v as f32).collect();
    for p in [wrist_r - goal, wrist_l - goal, goal] {
        x.extend([p.x as f32, p.y as f32, p.z as f32]);
    }
    x
}

/// One member: `y = w3·tanh(w2·tanh(w1·x + b1) + b2) + b3` on standardised features.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// HIDDEN × features, row-major.
    pub w1: Vec<f32>,
    /// HIDDEN.
    pub b1: Vec<f32>,
    /// HIDDEN × HIDDEN, row-major.
    pub w2: Vec<f32>,
    /// HIDDEN.
    pub b2: Vec<f32>,
    /// HIDDEN.
    pub w3: Vec<f32>,
    /// The output's bias.
    pub b3: f32,
}

impl Mlp {
    fn inputs(&self) -> usize {
        self.w1.len() / HIDDEN
    }

    /// The member's output for standardised features `x`.
    pub fn forward(&self, x: &[f32]) -> f32 {
        let nf = self.inputs();
        let layer = |w: &[f32], b: &[f32], x: &[f32], n: usize| -> Vec<f32> {
            (0..HIDDEN)
                .map(|o| {
                    let row = &w[o * n..(o + 1) * n];
                    (b[o] + row.iter().zip(x).map(|(a, b)| a * b).sum::<f32>()).tanh()
                })
                .collect()
        };
        let h1 = layer(&self.w1, &self.b1, x, nf);
        let h2 = layer(&self.w2, &self.b2, &h1, HIDDEN);
        self.b3 + self.w3.iter().zip(&h2).map(|(a, b)| a * b).sum::<f32>()
    }
}

/// What an ensemble was trained for and how well it did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ValueMeta {
    /// Actor and environment names.
    pub actor: String,
    /// Environment name.
    pub environment: String,
    /// The planner's horizon (controls), control skip and cost weights it was trained with.
    pub horizon: u32,
    /// Physics steps per control.
    pub control_skip: u32,
    /// p1–p4 of the rollout cost.
    pub weights: [f32; 4],
    /// p5, the cost of the wrists' squared speed (0 in files written before it existed).
    pub speed_weight: f32,
    /// Controls after the horizon that the value covers (fitted rounds × horizon).
    pub covers: u32,
    /// Everything else worth keeping (seed, sizes, held-out errors), as text.
    pub notes: Vec<(String, String)>,
}

/// The ensemble with its scalings.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueEnsemble {
    /// The members.
    pub members: Vec<Mlp>,
    /// Per feature: training mean and standard deviation.
    pub feature_mean: Vec<f32>,
    /// Per feature: standard deviation (never zero).
    pub feature_std: Vec<f32>,
    /// The cost's training mean and standard deviation.
    pub target_mean: f32,
    /// See `target_mean`.
    pub target_std: f32,
    /// The lowest and highest training target: the value is clamped to them,
    /// so the planner cannot chase a guess outside what the value has seen.
    pub target_range: [f32; 2],
    /// Cost per metre of the nearer wrist's distance to the goal, added to the
    /// members' combination: what the covered controls would cost if the wrist
    /// stayed where it is (p1 × physics steps covered). The members learn the
    /// rest, so a poor fit still points the right way.
    pub baseline: f32,
    /// Soft-minimum temperature (≤ 0: the mean), cost units.
    pub kappa: f32,
    /// Provenance.
    pub meta: ValueMeta,
}

/// The nearer wrist's distance to the goal, from raw features (`2·nv + 9` of them).
pub fn nearer_distance(x: &[f32]) -> f32 {
    assert!(x.len() >= 9, "value features are 2·nv + 9 numbers");
    let nv = (x.len() - 9) / 2;
    let norm = |v: &[f32]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    norm(&x[2 * nv..2 * nv + 3]).min(norm(&x[2 * nv + 3..2 * nv + 6]))
}

/// How the kernel combines member values (the mirror of `ensemble_value`).
pub fn combine(values: &[f32], kappa: f32) -> f32 {
    let lowest = values.iter().copied().fold(f32::INFINITY, f32::min);
    let n = values.len() as f32;
    if kappa <= 0.0 {
        return values.iter().sum::<f32>() / n;
    }
    let s: f32 = values.iter().map(|v| (-(v - lowest) / kappa).exp()).sum();
    lowest - kappa * (s / n).ln()
}

impl ValueEnsemble {
    /// Features the ensemble takes.
    pub fn inputs(&self) -> usize {
        self.feature_mean.len()
    }

    /// Each member's value (cost units) of raw features `x`.
    pub fn member_values(&self, x: &[f32]) -> Vec<f32> {
        let z: Vec<f32> = x
            .iter()
            .zip(self.feature_mean.iter().zip(&self.feature_std))
            .map(|(v, (m, s))| (v - m) / s)
            .collect();
        self.members
            .iter()
            .map(|m| m.forward(&z) * self.target_std + self.target_mean)
            .collect()
    }

    /// The combined value (cost units) of raw features `x`: the members'
    /// combination plus the baseline, clamped to the training targets' range.
    pub fn value(&self, x: &[f32]) -> f32 {
        let mut v = combine(&self.member_values(x), self.kappa);
        if self.baseline != 0.0 {
            v += self.baseline * nearer_distance(x);
        }
        v.clamp(self.target_range[0], self.target_range[1])
    }

    /// The kernel's packed weights (see `shaders/shared/value.wgsl`), with
    /// the scalings folded in: `w1' = w1/σ`, `b1' = b1 − w1'·μ`,
    /// `w3' = w3·σ_y`, `b3' = b3·σ_y + μ_y`; after the members, one vec4
    /// holds the target range and the baseline.
    pub fn pack(&self) -> Vec<[f32; 4]> {
        let nf = self.inputs();
        let nf4 = nf.div_ceil(4);
        let mut out = Vec::new();
        let push_row = |out: &mut Vec<[f32; 4]>, row: &[f32], len4: usize| {
            for i in 0..len4 {
                let mut v = [0.0_f32; 4];
                for (c, slot) in v.iter_mut().enumerate() {
                    *slot = row.get(4 * i + c).copied().unwrap_or(0.0);
                }
                out.push(v);
            }
        };
        for m in &self.members {
            let mut b1 = m.b1.clone();
            for (o, bias) in b1.iter_mut().enumerate() {
                let row: Vec<f32> = (0..nf)
                    .map(|i| m.w1[o * nf + i] / self.feature_std[i])
                    .collect();
                *bias -= row
                    .iter()
                    .zip(&self.feature_mean)
                    .map(|(w, mu)| w * mu)
                    .sum::<f32>();
                push_row(&mut out, &row, nf4);
            }
            push_row(&mut out, &b1, HIDDEN / 4);
            for o in 0..HIDDEN {
                push_row(&mut out, &m.w2[o * HIDDEN..(o + 1) * HIDDEN], HIDDEN / 4);
            }
            push_row(&mut out, &m.b2, HIDDEN / 4);
            let w3: Vec<f32> = m.w3.iter().map(|w| w * self.target_std).collect();
            push_row(&mut out, &w3, HIDDEN / 4);
            out.push([m.b3 * self.target_std + self.target_mean, 0.0, 0.0, 0.0]);
        }
        out.push([
            self.target_range[0],
            self.target_range[1],
            self.baseline,
            0.0,
        ]);
        out
    }

    /// Checks shapes and numbers; `what` names the source in errors.
    pub fn check(&self, what: &str) -> Result<(), Error> {
        let bad = |m: String| Error::Model(format!("value ensemble {what}: {m}"));
        let nf = self.inputs();
        if self.members.is_empty() || self.members.len() > MAX_MEMBERS {
            return Err(bad(format!(
                "{} members; 1 to {MAX_MEMBERS} are supported",
                self.members.len()
            )));
        }
        if self.feature_std.len() != nf || nf < 9 || !(nf - 9).is_multiple_of(2) {
            return Err(bad(format!(
                "{nf} feature means and {} deviations: expected 2·nv + 9 of each",
                self.feature_std.len()
            )));
        }
        for (i, m) in self.members.iter().enumerate() {
            let sizes = [
                (m.w1.len(), HIDDEN * nf, "w1"),
                (m.b1.len(), HIDDEN, "b1"),
                (m.w2.len(), HIDDEN * HIDDEN, "w2"),
                (m.b2.len(), HIDDEN, "b2"),
                (m.w3.len(), HIDDEN, "w3"),
            ];
            if let Some((got, want, name)) = sizes.iter().find(|(g, w, _)| g != w) {
                return Err(bad(format!(
                    "member{i}.{name} has {got} numbers, expected {want}"
                )));
            }
            let all =
                m.w1.iter()
                    .chain(&m.b1)
                    .chain(&m.w2)
                    .chain(&m.b2)
                    .chain(&m.w3);
            if !all.chain([&m.b3]).all(|x| x.is_finite()) {
                return Err(bad(format!("member{i} has a weight that is not finite")));
            }
        }
        let scales = self.feature_mean.iter().chain(&self.feature_std);
        let targets = [self.target_mean, self.target_std, self.kappa, self.baseline];
        if !scales
            .chain(&targets)
            .chain(&self.target_range)
            .all(|x| x.is_finite())
            || self.feature_std.iter().any(|&s| s <= 0.0)
            || self.target_std <= 0.0
            || self.target_range[0] > self.target_range[1]
        {
            return Err(bad("a scaling is not finite and positive".into()));
        }
        Ok(())
    }

    /// Writes the ensemble as safetensors.
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        self.check(&path.display().to_string())?;
        let nf = self.inputs();
        let mut tensors: Vec<(String, Vec<usize>, Vec<f32>)> = Vec::new();
        for (i, m) in self.members.iter().enumerate() {
            tensors.push((format!("member{i}.w1"), vec![HIDDEN, nf], m.w1.clone()));
            tensors.push((format!("member{i}.b1"), vec![HIDDEN], m.b1.clone()));
            tensors.push((format!("member{i}.w2"), vec![HIDDEN, HIDDEN], m.w2.clone()));
            tensors.push((format!("member{i}.b2"), vec![HIDDEN], m.b2.clone()));
            tensors.push((format!("member{i}.w3"), vec![1, HIDDEN], m.w3.clone()));
            tensors.push((format!("member{i}.b3"), vec![1], vec![m.b3]));
        }
        tensors.push(("feature_mean".into(), vec![nf], self.feature_mean.clone()));
        tensors.push(("feature_std".into(), vec![nf], self.feature_std.clone()));
        tensors.push(("target_mean".into(), vec![1], vec![self.target_mean]));
        tensors.push(("target_std".into(), vec![1], vec![self.target_std]));
        tensors.push(("target_range".into(), vec![2], self.target_range.to_vec()));
        tensors.push(("baseline".into(), vec![1], vec![self.baseline]));
        let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = tensors
            .into_iter()
            .map(|(n, s, v)| (n, s, v.iter().flat_map(|x| x.to_le_bytes()).collect()))
            .collect();
        let views = bytes
            .iter()
            .map(|(n, s, b)| {
                TensorView::new(Dtype::F32, s.clone(), b)
                    .map(|v| (n.clone(), v))
                    .map_err(|e| Error::Model(format!("value tensor {n}: {e}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let meta = &self.meta;
        let mut info: HashMap<String, String> = HashMap::from([
            ("format".into(), "bodygen value ensemble 1".into()),
            ("actor".into(), meta.actor.clone()),
            ("environment".into(), meta.environment.clone()),
            ("horizon".into(), meta.horizon.to_string()),
            ("control_skip".into(), meta.control_skip.to_string()),
            ("covers".into(), meta.covers.to_string()),
            (
                "weights".into(),
                meta.weights.map(|w| w.to_string()).join(","),
            ),
            ("speed_weight".into(), meta.speed_weight.to_string()),
            ("kappa".into(), self.kappa.to_string()),
            (
                "features".into(),
                "qpos, qvel, wrist_r - goal, wrist_l - goal, goal".into(),
            ),
        ]);
        info.extend(meta.notes.iter().cloned());
        let data = safetensors::serialize(views, Some(info))
            .map_err(|e| Error::Model(format!("value ensemble {}: {e}", path.display())))?;
        crate::io::write_file(path, &data)
    }

    /// Reads an ensemble written by [`ValueEnsemble::save`].
    pub fn load(path: &Path) -> Result<ValueEnsemble, Error> {
        let data = std::fs::read(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::from_bytes(&data, &path.display().to_string())
    }

    /// Parses safetensors bytes; `what` names them in errors.
    pub fn from_bytes(data: &[u8], what: &str) -> Result<ValueEnsemble, Error> {
        let bad = |m: String| Error::Model(format!("value ensemble {what}: {m}"));
        let (_, header) = safetensors::SafeTensors::read_metadata(data)
            .map_err(|e| bad(format!("not a safetensors file ({e})")))?;
        let st = safetensors::SafeTensors::deserialize(data)
            .map_err(|e| bad(format!("not a safetensors file ({e})")))?;
        let info = header.metadata().clone().unwrap_or_default();
        if info.get("format").map(String::as_str) != Some("bodygen value ensemble 1") {
            return Err(bad(
                "no \"bodygen value ensemble 1\" format in its metadata".into(),
            ));
        }
        let tensor = |name: &str| -> Result<Vec<f32>, Error> {
            let t = st
                .tensor(name)
                .map_err(|_| bad(format!("has no tensor {name}")))?;
            if t.dtype() != Dtype::F32 {
                return Err(bad(format!(
                    "tensor {name} is {:?}, expected F32",
                    t.dtype()
                )));
            }
            Ok(t.data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect())
        };
        let scalar = |name: &str| -> Result<f32, Error> {
            tensor(name)?
                .first()
                .copied()
                .ok_or_else(|| bad(format!("tensor {name} is empty")))
        };
        let count = (0..MAX_MEMBERS + 1)
            .take_while(|i| st.tensor(&format!("member{i}.w1")).is_ok())
            .count();
        let members = (0..count)
            .map(|i| {
                Ok(Mlp {
                    w1: tensor(&format!("member{i}.w1"))?,
                    b1: tensor(&format!("member{i}.b1"))?,
                    w2: tensor(&format!("member{i}.w2"))?,
                    b2: tensor(&format!("member{i}.b2"))?,
                    w3: tensor(&format!("member{i}.w3"))?,
                    b3: scalar(&format!("member{i}.b3"))?,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let number = |key: &str| -> Result<u32, Error> {
            info.get(key)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| bad(format!("metadata {key} is missing or not a number")))
        };
        let weights: Vec<f32> = info
            .get("weights")
            .map(|w| w.split(',').filter_map(|x| x.parse().ok()).collect())
            .unwrap_or_default();
        let weights: [f32; 4] = weights
            .try_into()
            .map_err(|_| bad("metadata weights is not four numbers".into()))?;
        let known = [
            "format",
            "actor",
            "environment",
            "horizon",
            "control_skip",
            "covers",
            "weights",
            "speed_weight",
            "kappa",
            "features",
        ];
        let mut notes: Vec<(String, String)> = info
            .iter()
            .filter(|(k, _)| !known.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        notes.sort();
        let ensemble = ValueEnsemble {
            members,
            feature_mean: tensor("feature_mean")?,
            feature_std: tensor("feature_std")?,
            target_mean: scalar("target_mean")?,
            target_std: scalar("target_std")?,
            target_range: tensor("target_range")?
                .try_into()
                .map_err(|_| bad("tensor target_range is not two numbers".into()))?,
            baseline: scalar("baseline")?,
            kappa: info
                .get("kappa")
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| bad("metadata kappa is missing or not a number".into()))?,
            meta: ValueMeta {
                actor: info.get("actor").cloned().unwrap_or_default(),
                environment: info.get("environment").cloned().unwrap_or_default(),
                horizon: number("horizon")?,
                control_skip: number("control_skip")?,
                weights,
                speed_weight: match info.get("speed_weight") {
                    None => 0.0,
                    Some(v) => v
                        .parse()
                        .ok()
                        .filter(|w: &f32| w.is_finite() && *w >= 0.0)
                        .ok_or_else(|| {
                            bad(format!(
                                "metadata speed_weight {v:?} is not a weight (finite, ≥ 0)"
                            ))
                        })?,
                },
                covers: number("covers")?,
                notes,
            },
        };
        ensemble.check(what)?;
        Ok(ensemble)
    }

    /// The shipped ensemble for an actor in an environment, if there is one:
    /// `scenes/values/<actor>-<environment>.safetensors` (built in).
    pub fn builtin(actor: &str, environment: &str) -> Option<Result<ValueEnsemble, Error>> {
        let name = format!("{actor}-{environment}");
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, bytes)| Self::from_bytes(bytes, &format!("scenes/values/{n}.safetensors")))
    }
}

/// The shipped ensembles, by `<actor>-<environment>` (made by
/// `bodygen train-value` with its defaults; see the README).
const BUILTIN: [(&str, &[u8]); 6] = [
    (
        "male-standing",
        include_bytes!("../../scenes/values/male-standing.safetensors"),
    ),
    (
        "female-standing",
        include_bytes!("../../scenes/values/female-standing.safetensors"),
    ),
    (
        "male-sitting",
        include_bytes!("../../scenes/values/male-sitting.safetensors"),
    ),
    (
        "female-sitting",
        include_bytes!("../../scenes/values/female-sitting.safetensors"),
    ),
    (
        "male-obstacle",
        include_bytes!("../../scenes/values/male-obstacle.safetensors"),
    ),
    (
        "female-obstacle",
        include_bytes!("../../scenes/values/female-obstacle.safetensors"),
    ),
];

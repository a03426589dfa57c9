//! Specialises the rollout kernel to one model: each `// specialize: NAME` …
//! `// end specialize` function of `shaders/rollout.wgsl` is replaced by
//! straight-line code for this model's tree, with its numbers as literals.
//! The rollout host (`gpu::rollout`) compiles the result; it reads the packed
//! model (`gpu::layout`) and nothing of the host.
//!
//! Why: the generic kernel walks the tree with loops whose bounds and indices
//! come from the model buffer. On a software adapter every loop iteration costs
//! mask and limiter bookkeeping and every dynamically indexed private array
//! lives in memory; with the tree unrolled and every index a constant, the
//! compiler keeps the state in registers and folds zeros and unit axes. The
//! operations and their order are the generic kernel's, so the CPU mirror of
//! the generic kernel checks the specialised one (`kernels-tests/rollout.rs`),
//! and the generic kernel on the device checks it block by block
//! (`kernels-tests/specialize.rs`).
//!
//! `wgsl` holds the indenting writer and the literals; `emit` one emitter per
//! block, named after the WGSL function it writes.

mod emit;
mod wgsl;

use std::fmt::Write as _;
use std::ops::Range;

use super::layout::{GpuModel, NONE, Params, Sizes};
use crate::error::Error;

/// A specialisable function of `shaders/rollout.wgsl` (its `// specialize:` block).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Block {
    /// `kinematics`: body poses and joint axes from the positions.
    Kinematics,
    /// `velocities`: body velocities from the joint velocities.
    Velocities,
    /// `bias_forces`: Coriolis, centrifugal and gravity forces.
    BiasForces,
    /// `mass_matrix`: the joint-space mass matrix.
    MassMatrix,
    /// `controls`: the motors' controls of a control interval.
    Controls,
    /// `forces`: springs, dampers, motors, limits, implicit damping.
    Forces,
    /// `contacts`: the penalty contacts.
    Contacts,
    /// `solve`: the Cholesky solve for the accelerations.
    Solve,
    /// `integrate`: the semi-implicit Euler step.
    Integrate,
    /// `load_state`: reading a start or carried state.
    LoadState,
    /// `store_state`: writing the carried state.
    StoreState,
    /// `site_positions`: the wrists and the head.
    SitePositions,
    /// `value_features`: the value ensemble's inputs.
    ValueFeatures,
}

impl Block {
    /// Every block, in the kernel's order of a step.
    pub const ALL: [Block; 13] = [
        Block::Kinematics,
        Block::Velocities,
        Block::BiasForces,
        Block::MassMatrix,
        Block::Controls,
        Block::Forces,
        Block::Contacts,
        Block::Solve,
        Block::Integrate,
        Block::LoadState,
        Block::StoreState,
        Block::SitePositions,
        Block::ValueFeatures,
    ];

    /// The WGSL function the block is (the name after `// specialize:`).
    pub fn name(self) -> &'static str {
        match self {
            Block::Kinematics => "kinematics",
            Block::Velocities => "velocities",
            Block::BiasForces => "bias_forces",
            Block::MassMatrix => "mass_matrix",
            Block::Controls => "controls",
            Block::Forces => "forces",
            Block::Contacts => "contacts",
            Block::Solve => "solve",
            Block::Integrate => "integrate",
            Block::LoadState => "load_state",
            Block::StoreState => "store_state",
            Block::SitePositions => "site_positions",
            Block::ValueFeatures => "value_features",
        }
    }

    /// The block's function specialised to `target`.
    fn emit(self, target: &Target) -> String {
        match self {
            Block::Kinematics => emit::kinematics(target),
            Block::Velocities => emit::velocities(target),
            Block::BiasForces => emit::bias_forces(target),
            Block::MassMatrix => emit::mass_matrix(target),
            Block::Controls => emit::controls(target),
            Block::Forces => emit::forces(target),
            Block::Contacts => emit::contacts(target),
            Block::Solve => emit::solve(target),
            Block::Integrate => emit::integrate(target),
            Block::LoadState => emit::load_state(target),
            Block::StoreState => emit::store_state(target),
            Block::SitePositions => emit::site_positions(target),
            Block::ValueFeatures => emit::value_features(target),
        }
    }
}

/// The kernel source with every block specialised to `model` of `sizes`;
/// `params` is the kernel's fixed parameters, of which its flags (contacts,
/// limits, implicit damping) and cost sites are written in as constants.
pub fn specialize(
    template: &str,
    model: &GpuModel,
    sizes: &Sizes,
    params: &Params,
) -> Result<String, Error> {
    specialize_blocks(template, model, sizes, params, &Block::ALL)
}

/// As [`specialize`], with only `blocks` specialised and the others left
/// generic (none: the template as it is, the generic kernel). For checking
/// one block at a time against the generic kernel.
pub fn specialize_blocks(
    template: &str,
    model: &GpuModel,
    sizes: &Sizes,
    params: &Params,
    blocks: &[Block],
) -> Result<String, Error> {
    let target = Target {
        model,
        sizes,
        params,
    };
    let parts: Vec<(Block, String)> = blocks.iter().map(|&b| (b, b.emit(&target))).collect();
    replace_marked(template, &parts)
}

/// What the emitters write in: the packed model, its sizes and the kernel's
/// fixed parameters.
struct Target<'a> {
    model: &'a GpuModel,
    sizes: &'a Sizes,
    params: &'a Params,
}

impl Target<'_> {
    /// Body `b`'s parent body.
    fn parent(&self, b: usize) -> usize {
        self.model.bodies[b].topo[0] as usize
    }

    /// Body `b`'s own joints (dofs).
    fn joints_of(&self, b: usize) -> Range<usize> {
        let t = self.model.bodies[b].topo;
        t[1] as usize..(t[1] + t[2]) as usize
    }

    /// The dofs on the path from body `b` to the root, nearest first.
    fn chain(&self, b: usize) -> Vec<usize> {
        self.dofs_from(self.model.bodies[b].topo[3])
    }

    /// The dofs above dof `j` on its path to the root (not `j`), nearest first.
    fn chain_above(&self, j: usize) -> Vec<usize> {
        self.dofs_from(self.model.joints[j].topo[2])
    }

    /// Dof `first` and its ancestors, nearest first (none for `NONE`).
    fn dofs_from(&self, first: u32) -> Vec<usize> {
        std::iter::successors((first != NONE).then_some(first), |&j| {
            let parent = self.model.joints[j as usize].topo[2];
            (parent != NONE).then_some(parent)
        })
        .map(|j| j as usize)
        .collect()
    }

    /// Whether `flag` (a `FLAG_*` of `gpu::layout`) is set.
    fn has(&self, flag: u32) -> bool {
        self.params.flags & flag != 0
    }
}

/// Replaces each `// specialize: NAME` … `// end specialize` block of
/// `template` named in `parts` by its text (headed `// specialised: NAME`);
/// blocks not in `parts` stay as they are. A block the specialiser does not
/// know, or a part without a block, is an error.
fn replace_marked(template: &str, parts: &[(Block, String)]) -> Result<String, Error> {
    let mut out = String::with_capacity(template.len() * 4);
    let mut lines = template.lines();
    let mut used = Vec::new();
    while let Some(line) = lines.next() {
        let Some(name) = line.trim().strip_prefix("// specialize: ") else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        let block = Block::ALL
            .into_iter()
            .find(|b| b.name() == name.trim())
            .ok_or_else(|| Error::Gpu(format!("rollout kernel: no specialisation for {name}")))?;
        let Some((_, code)) = parts.iter().find(|(b, _)| *b == block) else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        for l in lines.by_ref() {
            if l.trim() == "// end specialize" {
                break;
            }
        }
        let _ = writeln!(out, "// specialised: {name}");
        out.push_str(code);
        used.push(block);
    }
    if let Some((missing, _)) = parts.iter().find(|(b, _)| !used.contains(b)) {
        return Err(Error::Gpu(format!(
            "rollout kernel: the template has no block for {}",
            missing.name()
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::layout::{FLAG_CONTACT, FLAG_EULERDAMP, FLAG_LIMIT};
    use crate::scene::{ACTORS, ENVIRONMENTS, Scene};

    fn template() -> String {
        crate::gpu::shaders::source("rollout").expect("source")
    }

    /// A scene's packed model, its sizes, and parameters with contacts,
    /// limits and implicit damping on and the cost sites the model's own.
    fn target(env: &str, actor: &str) -> (GpuModel, Sizes, Params) {
        let model = Scene::load(env, actor).expect("scene").model;
        let (gpu_model, sizes) =
            GpuModel::from_model(&model, &vec![0.3; model.nu()]).expect("pack");
        let site = |name: &str| {
            let s = &model.sites[model.site_id(name).expect("site")];
            (
                s.body as u32,
                [s.pos.x as f32, s.pos.y as f32, s.pos.z as f32, 0.0],
            )
        };
        let ((wrist_r_body, wrist_r_pos), (wrist_l_body, wrist_l_pos), (head_body, head_pos)) =
            (site("wrist_r"), site("wrist_l"), site("head"));
        let params = Params {
            flags: FLAG_CONTACT | FLAG_LIMIT | FLAG_EULERDAMP,
            wrist_r_body,
            wrist_r_pos,
            wrist_l_body,
            wrist_l_pos,
            head_body,
            head_pos,
            ..Params::default()
        };
        (gpu_model, sizes, params)
    }

    /// Every built-in scene's specialised kernel parses and validates (no device needed).
    #[test]
    fn specialised_kernels_validate_for_every_scene() {
        for (env, _) in ENVIRONMENTS {
            for (actor, _) in ACTORS {
                let (model, sizes, params) = target(env, actor);
                let text = specialize(&template(), &model, &sizes, &params).expect("specialise");
                if let Err(e) = crate::gpu::shaders::validate_source("rollout (specialised)", &text)
                {
                    panic!("{env}/{actor}: {e}");
                }
            }
        }
    }

    /// The template marks every block the specialiser writes, and each block
    /// specialised alone (the rest generic) still validates.
    #[test]
    fn each_block_alone_validates() {
        let (model, sizes, params) = target("obstacle", "female");
        let generic =
            specialize_blocks(&template(), &model, &sizes, &params, &[]).expect("generic");
        assert_eq!(generic, template(), "no blocks: the template unchanged");
        for block in Block::ALL {
            let text = specialize_blocks(&template(), &model, &sizes, &params, &[block])
                .unwrap_or_else(|e| panic!("{}: {e}", block.name()));
            assert_eq!(
                text.matches("// specialised: ").count(),
                1,
                "{}",
                block.name()
            );
            if let Err(e) = crate::gpu::shaders::validate_source(block.name(), &text) {
                panic!("{} alone: {e}", block.name());
            }
        }
    }

    #[test]
    fn an_unknown_block_in_the_template_is_refused() {
        let (model, sizes, params) = target("standing", "male");
        let template = "// specialize: teleport\nfn teleport() {}\n// end specialize\n";
        let e =
            specialize_blocks(template, &model, &sizes, &params, &[]).expect_err("unknown block");
        assert!(e.to_string().contains("teleport"), "{e}");
        let e = specialize("fn main() {}\n", &model, &sizes, &params).expect_err("missing blocks");
        assert!(e.to_string().contains("no block for"), "{e}");
    }
}

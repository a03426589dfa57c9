//! The one way to build a scene's planner: its actor's model in its
//! environment, with the value ensemble shipped for that pair (or another,
//! or none). `plan`, `infer`, `run`, `stream` and the value's training all
//! build theirs here, so a change to how a planner is made has one home.

use std::path::PathBuf;

use super::{PlanConfig, Planner};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::scene::{Scene, TABLE_HEIGHT};
use crate::value::ValueEnsemble;

/// Which value ensemble a planner adds at the horizon's end.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ValueChoice {
    /// The ensemble shipped for the scene's actor and environment (none if
    /// none ships).
    Builtin,
    /// No value: the cost is the horizon's alone.
    None,
    /// A safetensors file written by `bodygen train-value`.
    File(PathBuf),
    /// A folder laid out as `scenes/values` is, one
    /// `<actor>-<environment>.safetensors` per scene: an experiment over
    /// several scenes with values trained for other planner settings (a speed
    /// cost, other weights) needs one per scene, and no rebuild.
    Folder(PathBuf),
}

impl ValueChoice {
    /// `builtin`, `none`, a folder (one file per scene, as `scenes/values`)
    /// or a file path (the `--value` flag's forms).
    pub fn parse(text: &str) -> ValueChoice {
        match text {
            "builtin" => ValueChoice::Builtin,
            "none" => ValueChoice::None,
            path if std::path::Path::new(path).is_dir() => ValueChoice::Folder(PathBuf::from(path)),
            path => ValueChoice::File(PathBuf::from(path)),
        }
    }

    /// The ensemble this choice names for `scene`, and notes for the user
    /// (none ships for the scene; it was trained for another scene).
    pub fn resolve(&self, scene: &Scene) -> Result<(Option<ValueEnsemble>, Vec<String>), Error> {
        let mut notes = Vec::new();
        let value = match self {
            ValueChoice::None => return Ok((None, notes)),
            ValueChoice::Builtin => {
                match ValueEnsemble::builtin(&scene.actor, &scene.environment) {
                    Some(v) => v?,
                    None => {
                        notes.push(format!(
                            "note: no value ensemble ships for {} in {}; planning without one",
                            scene.actor, scene.environment
                        ));
                        return Ok((None, notes));
                    }
                }
            }
            ValueChoice::File(path) => ValueEnsemble::load(path)?,
            ValueChoice::Folder(folder) => {
                let path =
                    folder.join(format!("{}-{}.safetensors", scene.actor, scene.environment));
                if !path.is_file() {
                    return Err(Error::Invalid(format!(
                        "{}: no value ensemble for {} in {} there (a value folder holds <actor>-<environment>.safetensors per scene)",
                        path.display(),
                        scene.actor,
                        scene.environment
                    )));
                }
                ValueEnsemble::load(&path)?
            }
        };
        if value.meta.actor != scene.actor || value.meta.environment != scene.environment {
            notes.push(format!(
                "warning: the value ensemble was trained for {} in {}, not {} in {}",
                value.meta.actor, value.meta.environment, scene.actor, scene.environment
            ));
        }
        Ok((Some(value), notes))
    }
}

impl Planner {
    /// A planner of `scene`'s actor in its environment (the table at
    /// [`TABLE_HEIGHT`]) with `value` at the horizon's end.
    pub fn for_scene(
        ctx: &GpuContext,
        scene: &Scene,
        config: &PlanConfig,
        value: Option<&ValueEnsemble>,
    ) -> Result<Planner, Error> {
        Planner::with_value(ctx, &scene.model, config, TABLE_HEIGHT, value)
    }

    /// [`Planner::for_scene`] with the value ensemble `choice` names for the
    /// scene ([`ValueChoice::resolve`]; none where none ships, without a note).
    pub fn with_value_choice(
        ctx: &GpuContext,
        scene: &Scene,
        config: &PlanConfig,
        choice: &ValueChoice,
    ) -> Result<Planner, Error> {
        let (value, _notes) = choice.resolve(scene)?;
        Planner::for_scene(ctx, scene, config, value.as_ref())
    }
}

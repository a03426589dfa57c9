//! `bodygen scene`: a scene's top and side views, to check its layout before
//! planning in it.

use std::path::PathBuf;

use clap::Args;

use crate::dynamics::Data;
use crate::error::Error;
use crate::io::write_file;
use crate::report::scene_view::scene_svg;
use crate::scene::Scene;

/// `bodygen scene`'s flags.
#[derive(Args, Debug)]
pub struct SceneArgs {
    /// Environment: standing, sitting, obstacle, or an MJCF path.
    #[arg(long, default_value = "standing")]
    scene: String,
    /// Actor: male, female, or an MJCF path.
    #[arg(long, default_value = "male")]
    actor: String,
    /// Where to write the SVG.
    #[arg(long)]
    out: PathBuf,
}

impl SceneArgs {
    /// Draws the scene in its start pose to `--out`.
    pub fn run(self) -> Result<(), Error> {
        let scene = Scene::load(&self.scene, &self.actor)?;
        let data = Data::new(&scene.model);
        write_file(&self.out, scene_svg(&scene, &data).as_bytes())?;
        eprintln!(
            "wrote {} ({} in {})",
            self.out.display(),
            scene.actor,
            scene.environment
        );
        Ok(())
    }
}

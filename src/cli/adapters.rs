//! `bodygen adapters`, and the GPU adapter the other commands open: listing
//! and choosing are one concern, so that `adapters` shows what they get.

use clap::Args;

use crate::error::Error;
use crate::gpu::context::{AdapterRequest, GpuContext, adapters, describe};

/// `bodygen adapters`'s flags (none).
#[derive(Args, Debug)]
pub struct AdaptersArgs {}

impl AdaptersArgs {
    /// Prints the adapters, best first, the one used marked `*`.
    pub fn run(self) -> Result<(), Error> {
        let found = adapters(&AdapterRequest::default())?;
        if found.is_empty() {
            return Err(Error::Gpu(
                "no adapters: install mesa-vulkan-drivers (lavapipe) or a GPU driver".into(),
            ));
        }
        for (i, a) in found.iter().enumerate() {
            println!(
                "{}{}",
                if i == 0 { "* " } else { "  " },
                describe(&a.get_info())
            );
        }
        Ok(())
    }
}

/// The adapter named by `--adapter` (a substring of its name; the best when
/// left out), said on stderr.
pub fn open(adapter: Option<String>) -> Result<GpuContext, Error> {
    let ctx = GpuContext::new(&AdapterRequest {
        name: adapter,
        backends: None,
    })?;
    crate::gpu::context::announce(&ctx.info);
    Ok(ctx)
}

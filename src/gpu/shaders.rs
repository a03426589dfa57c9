//! The WGSL kernels in `shaders/`, with the tiny `#import` preprocessor that
//! pulls in `shaders/shared/*.wgsl`, and their validation by naga (no device
//! needed: `cargo test` checks every kernel).

use crate::error::Error;

/// Shared files a kernel may `#import`, by the path written after `#import`.
const SHARED: [(&str, &str); 3] = [
    (
        "shared/types.wgsl",
        include_str!("../../shaders/shared/types.wgsl"),
    ),
    (
        "shared/math.wgsl",
        include_str!("../../shaders/shared/math.wgsl"),
    ),
    (
        "shared/value.wgsl",
        include_str!("../../shaders/shared/value.wgsl"),
    ),
];

/// Every kernel: name (its file is `shaders/<name>.wgsl`) and source.
pub const KERNELS: [(&str, &str); 3] = [
    ("rollout", include_str!("../../shaders/rollout.wgsl")),
    ("mppi", include_str!("../../shaders/mppi.wgsl")),
    ("peak", include_str!("../../shaders/peak.wgsl")),
];

/// A kernel's source with its imports inlined (each shared file once).
pub fn source(kernel: &str) -> Result<String, Error> {
    let (_, text) = KERNELS
        .iter()
        .find(|(n, _)| *n == kernel)
        .ok_or_else(|| Error::Gpu(format!("no kernel called {kernel}")))?;
    let mut out = String::new();
    let mut seen = Vec::new();
    inline(kernel, text, &mut out, &mut seen)?;
    Ok(out)
}

fn inline(file: &str, text: &str, out: &mut String, seen: &mut Vec<String>) -> Result<(), Error> {
    for (n, line) in text.lines().enumerate() {
        match line.trim().strip_prefix("#import ") {
            Some(path) => {
                let path = path.trim();
                if seen.iter().any(|s| s == path) {
                    continue;
                }
                let (_, shared) = SHARED.iter().find(|(p, _)| *p == path).ok_or_else(|| {
                    Error::Gpu(format!(
                        "shaders/{file}.wgsl:{}: #import of unknown file {path}",
                        n + 1
                    ))
                })?;
                seen.push(path.to_string());
                inline(path, shared, out, seen)?;
            }
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    Ok(())
}

/// Parses and validates a kernel with naga; errors name the kernel, line and column.
pub fn validate(kernel: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), Error> {
    validate_source(kernel, &source(kernel)?)
}

/// Parses and validates WGSL `text` (a kernel, perhaps specialised) with naga.
pub fn validate_source(
    kernel: &str,
    text: &str,
) -> Result<(naga::Module, naga::valid::ModuleInfo), Error> {
    let text = text.to_string();
    let label = format!("shaders/{kernel}.wgsl (imports inlined)");
    let module = naga::front::wgsl::parse_str(&text).map_err(|e| {
        Error::Gpu(format!(
            "kernel {kernel} does not parse:\n{}",
            e.emit_to_string_with_path(&text, &label)
        ))
    })?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .map_err(|e| {
        Error::Gpu(format!(
            "kernel {kernel} is invalid:\n{}",
            e.emit_to_string_with_path(&text, &label)
        ))
    })?;
    Ok((module, info))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kernel_parses_and_validates() {
        for (name, _) in KERNELS {
            if let Err(e) = validate(name) {
                panic!("{e}");
            }
        }
    }

    #[test]
    fn a_broken_kernel_is_reported_with_its_line() {
        let text = "fn main() { let x: f32 = 1u; }";
        let e = naga::front::wgsl::parse_str(text)
            .map(|_| ())
            .map_err(|e| e.emit_to_string_with_path(text, "t.wgsl"));
        let message = match e {
            Ok(()) => match naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::default(),
            )
            .validate(&naga::front::wgsl::parse_str(text).unwrap_or_default())
            {
                Ok(_) => String::new(),
                Err(e) => e.emit_to_string_with_path(text, "t.wgsl"),
            },
            Err(m) => m,
        };
        assert!(message.contains("t.wgsl:1"), "{message}");
    }
}

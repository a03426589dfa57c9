//! The library's one error type. Every variant says what went wrong and where
//! (file, line, element, step), and, where there is one, what to do about it.

use std::path::PathBuf;

/// Everything that can go wrong in bodygen, from a malformed MJCF file to a
/// simulation that blew up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A problem in an MJCF file, located at a line and column (1-based).
    #[error("{}:{line}:{column}: {message}", file.display())]
    Mjcf {
        /// The file (or `<string>` for in-memory input).
        file: PathBuf,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
        /// What is wrong and what to do.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A problem in a CSV input, located at a 1-based line.
    #[error("{}:{line}: {message}", file.display())]
    Csv {
        /// The file.
        file: PathBuf,
        /// 1-based line (the header is line 1).
        line: u64,
        /// What is wrong and what to do.
        message: String,
    },
    /// A model or scene is valid MJCF but cannot be used the way it was asked.
    #[error("{0}")]
    Model(String),
    /// The simulation produced a non-finite state.
    #[error(
        "simulation diverged at step {step} (t = {time:.4} s): {what}; lower the timestep or the actuator forces"
    )]
    Diverged {
        /// The step (0-based) whose result was not finite.
        step: u64,
        /// Simulated time in seconds when it happened.
        time: f64,
        /// Which quantity was not finite.
        what: String,
    },
    /// No usable GPU adapter, a device that was lost, or a kernel that failed
    /// validation; the message names the adapter or kernel and the fix.
    #[error("{0}")]
    Gpu(String),
    /// A command-line argument that cannot be used (only the CLI's own
    /// checks of its flags give this).
    #[error("{0}")]
    Usage(String),
    /// A value the library cannot use: the message names it, where it came
    /// from and what is allowed.
    #[error("{0}")]
    Invalid(String),
    /// The job was asked to stop ([`crate::interrupt`]); the message says
    /// what was finished and how to go on.
    #[error("{0}")]
    Interrupted(String),
}

/// Shorthand for results with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// A number as an error message shows it: as Rust writes it, unless it is
/// so large or small that it would run to hundreds of digits, then in
/// exponent form (`1e308`, not 309 digits).
pub fn readable(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-6..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn numbers_in_messages_stay_short() {
        use super::readable;
        assert_eq!(readable(0.01), "0.01");
        assert_eq!(readable(-10.0), "-10");
        assert_eq!(readable(1e308), "1e308");
        assert_eq!(readable(-3e-12), "-3e-12");
        assert_eq!(readable(f64::NAN), "NaN");
        assert_eq!(readable(0.0), "0");
    }
}

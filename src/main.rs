//! The `bodygen` command line; see `bodygen --help`.

fn main() -> std::process::ExitCode {
    quiet_headless_display_probe();
    bodygen::cli::main()
}

/// On a machine with no display session (neither `WAYLAND_DISPLAY` nor
/// `XDG_RUNTIME_DIR` set), runs this program again in place (`exec`: the
/// same process, so signals and exit codes are untouched) with
/// `WAYLAND_DISPLAY` naming a path that does not exist. Mesa's Vulkan
/// driver asks libwayland for a display when it starts, and libwayland,
/// finding no `XDG_RUNTIME_DIR` to look in, prints "error: XDG_RUNTIME_DIR
/// is invalid or not set in the environment." twice, which a user reads as
/// bodygen failing. An absolute `WAYLAND_DISPLAY` needs no `XDG_RUNTIME_DIR`
/// and fails to connect quietly, as there was nothing to connect to anyway.
/// (Setting the variable in this process would take `unsafe`, which the
/// crate forbids.) If the program cannot be run again, it goes on as it is.
fn quiet_headless_display_probe() {
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        let unset = |name: &str| std::env::var_os(name).is_none_or(|v| v.is_empty());
        if unset("WAYLAND_DISPLAY")
            && unset("XDG_RUNTIME_DIR")
            && let Ok(me) = std::env::current_exe()
        {
            let mut args = std::env::args_os();
            let argv0 = args.next().unwrap_or_else(|| me.clone().into_os_string());
            // `exec` returns only if it failed; then carry on, merely noisier.
            let _ = std::process::Command::new(&me)
                .arg0(argv0)
                .args(args)
                .env(
                    "WAYLAND_DISPLAY",
                    "/nonexistent/bodygen-headless-no-display",
                )
                .exec();
        }
    }
}

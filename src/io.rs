//! Writing results: every file the library writes goes through here, so that
//! a killed run never leaves half a file under a final name, and an output
//! path never replaces what it should not touch.
//!
//! A regular file (or a new one) is written atomically: a temporary
//! `<name>.partial` beside it, then a rename. A symbolic link is followed,
//! and the file it points to is replaced the same way (the link stays a
//! link). A device, pipe or socket (`/dev/null`, `/dev/stdout`, a FIFO) is
//! written through directly: renaming over it would replace the device node
//! with a regular file. A folder is refused.

use std::path::{Path, PathBuf};

use crate::error::Error;

/// Longest chain of symbolic links followed before the path is refused.
const MAX_LINKS: usize = 40;

/// Writes a file: atomically for a regular file, through for a device or
/// pipe, to its target for a symbolic link (see the module's doc), making
/// its folder first.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let path = resolve_links(path)?;
    match std::fs::metadata(&path) {
        Ok(meta) if meta.is_dir() => {
            return Err(Error::io(
                &path,
                std::io::Error::other("is a folder, not a file to write"),
            ));
        }
        Ok(meta) if !meta.is_file() => {
            // A device, pipe or socket: write through, never rename over it.
            return std::fs::write(&path, bytes).map_err(|e| Error::io(&path, e));
        }
        _ => {}
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = partial(&path);
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(&path, e)
    })
}

/// `path` with every symbolic link of its last component followed (a
/// relative link is relative to the link's folder); a dangling link gives
/// the path it points to, which is then created.
fn resolve_links(path: &Path) -> Result<PathBuf, Error> {
    let mut path = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&path) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let target = std::fs::read_link(&path).map_err(|e| Error::io(&path, e))?;
                path = match path.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(path),
        }
    }
    Err(Error::io(
        &path,
        std::io::Error::other(format!("more than {MAX_LINKS} symbolic links in a chain")),
    ))
}

/// The temporary beside `path`: its whole name with `.partial` added.
fn partial(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// An error if `output` names one of `inputs` (after links): a command
/// must not write over what it reads.
pub fn refuse_inputs<'a>(
    flag: &str,
    output: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<(), Error> {
    let Ok(out) = std::fs::canonicalize(output) else {
        return Ok(()); // not there yet: it is no input
    };
    for input in inputs {
        if std::fs::canonicalize(input).is_ok_and(|i| i == out) {
            return Err(Error::Usage(format!(
                "{flag} {} is one of the command's inputs ({}): choose another file to write",
                output.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

/// An error if `output` is one of the results `folders` or lies inside one
/// (after links; for an output not there yet, after its nearest parent that
/// is): a results folder is written by `bodygen run`, `merge` and `pool`
/// alone, and a command that reads one must not write over what it holds.
pub fn refuse_inside<'a>(
    flag: &str,
    output: &Path,
    folders: impl IntoIterator<Item = &'a Path>,
) -> Result<(), Error> {
    let out = resolved(output);
    for folder in folders {
        if let Ok(f) = std::fs::canonicalize(folder)
            && out.starts_with(&f)
        {
            return Err(Error::Usage(format!(
                "{flag} {} is inside the results folder {}, which only bodygen run, merge and pool \
                 write: choose a path outside it",
                output.display(),
                folder.display()
            )));
        }
    }
    Ok(())
}

/// `path` with its longest existing leading part resolved (links, `..`) and
/// the rest, not there yet, applied to it as written.
fn resolved(path: &Path) -> PathBuf {
    use std::path::Component;
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let components: Vec<Component> = absolute.components().collect();
    for split in (1..=components.len()).rev() {
        let prefix: PathBuf = components[..split].iter().collect();
        if let Ok(mut real) = std::fs::canonicalize(&prefix) {
            for c in &components[split..] {
                match c {
                    Component::ParentDir => {
                        real.pop();
                    }
                    Component::CurDir => {}
                    other => real.push(other),
                }
            }
            return real;
        }
    }
    absolute
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder, removed when the guard goes.
    fn dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("bodygen-io-{name}-"))
            .tempdir()
            .expect("dir")
    }

    #[test]
    fn an_output_inside_a_results_folder_is_refused_even_before_it_exists() {
        let tmp = dir("inside");
        let d = tmp.path();
        let results = d.join("results");
        std::fs::create_dir_all(results.join("trials")).expect("dir");
        let inside = |p: &Path| refuse_inside("--out", p, [results.as_path()]).is_err();
        assert!(inside(&results));
        assert!(inside(&results.join("run.json")));
        assert!(inside(&results.join("trials/new/deeper.csv")));
        assert!(inside(&d.join("elsewhere/../results/x.csv")));
        assert!(!inside(&d.join("results/../beside.csv")));
        assert!(!inside(&d.join("results-2/x.csv")));
    }

    #[test]
    fn a_regular_file_is_replaced_and_no_partial_is_left() {
        let tmp = dir("regular");
        let d = tmp.path();
        let p = d.join("out.csv");
        write_file(&p, b"one").expect("write");
        write_file(&p, b"two").expect("write");
        assert_eq!(std::fs::read(&p).expect("read"), b"two");
        assert_eq!(std::fs::read_dir(d).expect("list").count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_link_stays_a_link_and_its_target_is_written() {
        let tmp = dir("link");
        let d = tmp.path();
        let target = d.join("target.csv");
        std::fs::write(&target, b"old").expect("write");
        let link = d.join("link.csv");
        std::os::unix::fs::symlink("target.csv", &link).expect("link");
        write_file(&link, b"new").expect("write");
        assert!(
            std::fs::symlink_metadata(&link)
                .expect("meta")
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&target).expect("read"), b"new");
        // A dangling link creates what it points to.
        let dangling = d.join("dangling.csv");
        std::os::unix::fs::symlink(d.join("new.csv"), &dangling).expect("link");
        write_file(&dangling, b"made").expect("write");
        assert_eq!(std::fs::read(d.join("new.csv")).expect("read"), b"made");
        // A loop of links is refused, not followed for ever.
        std::os::unix::fs::symlink("b", d.join("a")).expect("link");
        std::os::unix::fs::symlink("a", d.join("b")).expect("link");
        let e = write_file(&d.join("a"), b"x").expect_err("a loop");
        assert!(e.to_string().contains("symbolic links"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn a_pipe_is_written_through_and_a_folder_refused() {
        use std::os::unix::fs::FileTypeExt;
        let tmp = dir("pipe");
        let d = tmp.path();
        let fifo = d.join("pipe");
        // A FIFO stands for any device: renaming over it would leave a regular file.
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let reader = {
                let fifo = fifo.clone();
                std::thread::spawn(move || std::fs::read(&fifo).expect("read the pipe"))
            };
            write_file(&fifo, b"through").expect("write to the pipe");
            assert_eq!(reader.join().expect("reader"), b"through");
            let kind = std::fs::symlink_metadata(&fifo).expect("meta").file_type();
            assert!(kind.is_fifo(), "the pipe is still a pipe");
        }
        let e = write_file(d, b"x").expect_err("a folder");
        assert!(e.to_string().contains("is a folder"), "{e}");
    }
}

//! Printing: JSON for machines, aligned tables for people, and progress
//! bars only when stderr is a terminal; and the one way output files are
//! written, [`write_atomically`].
//!
//! Everything the commands print on standard output goes through `say!`: a
//! reader that stops early (`inkine stats | head`) ends the command quietly,
//! as any Unix filter does, instead of a panic.

/// `println!` for the commands' output: a closed standard output (a broken
/// pipe) ends the process quietly with success, after what was written.
#[macro_export]
macro_rules! say {
    () => {
        $crate::output::say_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::output::say_line(format_args!($($arg)*))
    };
}

/// One line on standard output (`say!`). The reader that closed the pipe
/// asked for nothing more, and every database write before it is committed,
/// so the process ends there; any other failure to print is a panic, as
/// `println!`'s.
pub fn say_line(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    let written = out.write_fmt(args).and_then(|()| out.write_all(b"\n"));
    match written {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => panic!("failed printing to stdout: {e}"),
    }
}

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::Path;

/// Prints a value as pretty JSON on stdout.
pub fn json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    say!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Prints rows under a header, columns padded to their widest cell.
pub fn table(header: &[&str], rows: &[Vec<String>]) {
    let mut widths: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: Vec<&str>| {
        let mut s = String::new();
        for (i, (c, w)) in cells.iter().zip(&widths).enumerate() {
            if i > 0 {
                s.push_str("  ");
            }
            s.push_str(&format!("{c:<w$}"));
        }
        say!("{}", s.trim_end());
    };
    line(header.to_vec());
    for row in rows {
        line(row.iter().map(String::as_str).collect());
    }
}

/// An optional value as text, `-` when absent.
pub fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or_else(|| "-".to_string(), |v| v.to_string())
}

/// A progress bar over `len` units on a terminal; hidden otherwise.
pub fn progress(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    let style = ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} ({per_sec}, {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}

/// Writes the file at `path` all at once or not at all: `write` fills a temporary
/// file in the same directory (so that the rename stays on one file system), which
/// is flushed, synced and renamed onto `path` only if `write` returns `Ok`. On any
/// error the temporary file is removed and whatever was at `path` stays as it was,
/// so that a failed export leaves neither an empty nor a half-written file. The file
/// gets the permissions [`File::create`] would give it (0o666 less the umask), not the
/// temporary file's own 0o600.
pub fn write_atomically<T>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let shown = || path.display().to_string();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".inkine-").suffix(".part");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let temp = builder.tempfile_in(dir).with_context(shown)?;
    let (file, temp_path) = temp.into_parts();
    // `temp_path` removes the file when dropped: on every early return below.
    let mut w = BufWriter::new(file);
    let value = write(&mut w)?;
    let file = w
        .into_inner()
        .map_err(|e| e.into_error())
        .with_context(shown)?;
    // on disk before the rename, or a crash could leave the new name on no data
    file.sync_all().with_context(shown)?;
    drop(file);
    temp_path
        .persist(path)
        .map_err(|e| e.error)
        .with_context(shown)?;
    Ok(value)
}

/// [`write_atomically`] to `path`, or to standard output when `None`.
pub fn write_out<T>(
    path: Option<&Path>,
    write: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    match path {
        Some(p) => write_atomically(p, |w| write(w)),
        None => {
            let mut w = BufWriter::new(std::io::stdout().lock());
            let value = write(&mut w)?;
            w.flush()?;
            Ok(value)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names in `dir`, sorted.
    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_successful_write_lands_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, "old").unwrap();
        let n = write_atomically(&path, |w| {
            w.write_all(b"a,b\n1,2\n")?;
            Ok(2)
        })
        .unwrap();
        assert_eq!(n, 2);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n1,2\n");
        assert_eq!(names(dir.path()), ["out.csv"]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // as `File::create` under the umask, never the temporary file's 0o600 alone
            let created = dir.path().join("created");
            File::create(&created).unwrap();
            let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(&path), mode(&created));
        }
    }

    #[test]
    fn a_failed_write_leaves_nothing_and_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let fresh = dir.path().join("fresh.csv");
        let kept = dir.path().join("kept.csv");
        std::fs::write(&kept, "old").unwrap();
        for path in [&fresh, &kept] {
            let e = write_atomically(path, |w| -> anyhow::Result<()> {
                // half a file, flushed to the temporary file, then a failure
                w.write_all(&[b'x'; 20_000])?;
                w.flush()?;
                anyhow::bail!("no such gesture")
            })
            .unwrap_err();
            assert_eq!(e.to_string(), "no such gesture");
        }
        assert!(!fresh.exists());
        assert_eq!(std::fs::read_to_string(&kept).unwrap(), "old");
        assert_eq!(names(dir.path()), ["kept.csv"]);
    }

    #[test]
    fn a_missing_directory_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nope").join("out.csv");
        let e = write_atomically(&path, |_| Ok(())).unwrap_err();
        assert!(format!("{e:#}").contains("nope"), "{e:#}");
    }
}

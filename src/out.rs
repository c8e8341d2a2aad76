//! Everything the commands print to stdout goes through here, so that a closed stdout
//! (`graspdb query ... --json | head -c 100`) is an ordinary `BrokenPipe` error that `main`
//! turns into a quiet exit, never a panic of `println!`.

use serde::Serialize;
use std::io::{self, Write};

/// `println!` that returns the write error instead of panicking.
macro_rules! outln {
    () => {
        $crate::out::line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::out::line(format_args!($($arg)*))
    };
}
pub(crate) use outln;

/// Writes one line to stdout.
pub fn line(args: std::fmt::Arguments<'_>) -> io::Result<()> {
    let mut out = io::stdout().lock();
    out.write_fmt(args)?;
    out.write_all(b"\n")
}

/// Prints `value` as pretty JSON, one document.
pub fn print_json<T: Serialize + ?Sized>(value: &T) -> anyhow::Result<()> {
    line(format_args!("{}", serde_json::to_string_pretty(value)?))?;
    Ok(())
}

/// Prints `value` as compact JSON on one line.
pub fn print_json_line<T: Serialize + ?Sized>(value: &T) -> anyhow::Result<()> {
    line(format_args!("{}", serde_json::to_string(value)?))?;
    Ok(())
}

/// True when the error comes from writing to a closed pipe (the reader went away).
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<io::Error>()
            .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
    })
}

/// Writes the file at `path` through `write` (an `--out` or `--distances` file), into a sibling `.NAME.partial` first and renamed
/// over `path` only when all of it was written: a command that fails (or is killed) half way
/// leaves no half-written output under the name the user gave, nor a stale one replaced.
pub fn write_file(
    path: &std::path::Path,
    write: impl FnOnce(&mut io::BufWriter<std::fs::File>) -> io::Result<()>,
) -> io::Result<()> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(io::ErrorKind::InvalidInput, "the output path names no file")
    })?;
    let partial = path.with_file_name(format!(".{}.partial", name.to_string_lossy()));
    let result = std::fs::File::create(&partial).and_then(|f| {
        let mut w = io::BufWriter::new(f);
        write(&mut w)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()
    });
    match result.and_then(|()| std::fs::rename(&partial, path)) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(e)
        }
    }
}

//! Standard output and standard error, for every command of this crate (nothing here uses
//! `println!`, which panics when a write fails).
//!
//! - Every line for standard output goes through [`Out`], whose writes return a
//!   [`StdoutError`] instead of panicking. A command stops at the first one and [`finish`]
//!   turns it into the exit status: a closed pipe (`quadmesh check DIR | head`, EPIPE) ends
//!   the command quietly with status 141 (128 + SIGPIPE, what the shell reports for a
//!   classic tool killed by SIGPIPE: the work was cut short, so not 0); any other failure
//!   (`> /dev/full`, ENOSPC) is one line on standard error and status 1.
//! - Error lines go through [`err_line`], which ignores a failing standard error (there is
//!   nowhere left to report it) and keeps each message on one line.
//! - Paths in output lines are written with [`shown`]: as they are, unless they could split
//!   the line or be misread (see there).

use std::borrow::Cow;
use std::fmt::{self, Display, Write as _};
use std::io::{self, Write};
use std::path::Path;
use std::process::ExitCode;

/// The exit status of a command whose standard output was closed by its reader.
pub const CLOSED_PIPE_STATUS: u8 = 141;

/// A write to standard output failed.
#[derive(Debug)]
pub struct StdoutError(pub io::Error);

impl Display for StdoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write to standard output: {}", self.0)
    }
}

impl std::error::Error for StdoutError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.0)
    }
}

/// What a command returns: its exit status, or the failed write that stopped it.
pub type CmdResult = Result<ExitCode, StdoutError>;

/// Lines for standard output (or, in tests, any writer).
pub struct Out<W: Write = io::Stdout> {
    w: W,
}

impl Out {
    /// Standard output (line-buffered: each line is written when it ends).
    pub fn stdout() -> Self {
        Out { w: io::stdout() }
    }
}

impl<W: Write> Out<W> {
    /// Lines into `w`.
    pub fn new(w: W) -> Self {
        Out { w }
    }

    /// Writes `text` and a newline.
    pub fn line(&mut self, text: impl Display) -> Result<(), StdoutError> {
        writeln!(self.w, "{text}").map_err(StdoutError)
    }

    /// Writes `bytes` as they are.
    pub fn bytes(&mut self, bytes: &[u8]) -> Result<(), StdoutError> {
        self.w.write_all(bytes).map_err(StdoutError)
    }

    /// Writes out what is buffered.
    pub fn flush(&mut self) -> Result<(), StdoutError> {
        self.w.flush().map_err(StdoutError)
    }

    /// The writer.
    pub fn into_inner(self) -> W {
        self.w
    }
}

/// The exit status of a command's result, after flushing standard output (see the module
/// documentation for the rule).
pub fn finish(result: CmdResult, out: &mut Out) -> ExitCode {
    match result.and_then(|code| out.flush().map(|()| code)) {
        Ok(code) => code,
        Err(StdoutError(e)) if e.kind() == io::ErrorKind::BrokenPipe => {
            ExitCode::from(CLOSED_PIPE_STATUS)
        }
        Err(e) => {
            err_line(format_args!("error: {e}"));
            ExitCode::FAILURE
        }
    }
}

/// Writes one line to standard error: `msg` with its control characters escaped (so a
/// message naming a file with a newline in its name stays one line). A failing standard
/// error is ignored.
pub fn err_line(msg: impl Display) {
    let text = msg.to_string();
    let _ = writeln!(io::stderr().lock(), "{}", escape_controls(&text));
}

/// Writes `text` to standard error as it is (clap's multi-line messages); a failing
/// standard error is ignored.
pub fn err_text(text: &str) {
    let _ = io::stderr().lock().write_all(text.as_bytes());
}

/// `text` with every control character written as an escape (`\n`, `\r`, `\t`,
/// `\u{1b}`), other characters as they are.
pub fn escape_controls(text: &str) -> Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return Cow::Borrowed(text);
    }
    let mut s = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        push_escaped(&mut s, c, false);
    }
    Cow::Owned(s)
}

fn push_escaped(s: &mut String, c: char, in_quotes: bool) {
    match c {
        '\n' => s.push_str("\\n"),
        '\r' => s.push_str("\\r"),
        '\t' => s.push_str("\\t"),
        '\0' => s.push_str("\\0"),
        '"' | '\\' if in_quotes => {
            s.push('\\');
            s.push(c);
        }
        c if c.is_control() => {
            let _ = write!(s, "\\u{{{:x}}}", u32::from(c));
        }
        c => s.push(c),
    }
}

/// A path as output lines show it. It is written as it is unless that could split the line
/// or be misread: a path that is not valid UTF-8, contains a control character (a newline,
/// a tab, ...) or starts with a double quote is written in double quotes with Rust-style
/// escapes: `\n`, `\r`, `\t`, `\0`, `\"`, `\\`, `\u{1b}` for another control character and
/// `\xff` for a byte that is not UTF-8. So every output line is one line, and a quoted name
/// reads back unambiguously.
pub fn shown(path: &Path) -> Cow<'_, str> {
    if let Some(s) = path.to_str()
        && !s.starts_with('"')
        && !s.chars().any(char::is_control)
    {
        return Cow::Borrowed(s);
    }
    let mut s = String::from("\"");
    for chunk in path_bytes(path).utf8_chunks() {
        for c in chunk.valid().chars() {
            push_escaped(&mut s, c, true);
        }
        for b in chunk.invalid() {
            let _ = write!(s, "\\x{b:02x}");
        }
    }
    s.push('"');
    Cow::Owned(s)
}

#[cfg(unix)]
fn path_bytes(path: &Path) -> Cow<'_, [u8]> {
    use std::os::unix::ffi::OsStrExt as _;
    Cow::Borrowed(path.as_os_str().as_bytes())
}

#[cfg(not(unix))]
fn path_bytes(path: &Path) -> Cow<'_, [u8]> {
    match path.to_string_lossy() {
        Cow::Borrowed(s) => Cow::Borrowed(s.as_bytes()),
        Cow::Owned(s) => Cow::Owned(s.into_bytes()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_quoted_only_when_they_could_split_a_line() {
        assert_eq!(shown(Path::new("a/b c é.obj")), "a/b c é.obj");
        assert_eq!(shown(Path::new("a/new\nline.obj")), r#""a/new\nline.obj""#);
        assert_eq!(shown(Path::new("t\tab\r.obj")), r#""t\tab\r.obj""#);
        assert_eq!(shown(Path::new("\"q\".obj")), r#""\"q\".obj""#);
        assert_eq!(shown(Path::new("esc\u{1b}\\.obj")), r#""esc\u{1b}\\.obj""#);
        #[cfg(unix)]
        {
            use std::os::unix::ffi::OsStrExt as _;
            let p = Path::new(std::ffi::OsStr::from_bytes(b"x\xff\xfe.obj"));
            assert_eq!(shown(p), r#""x\xff\xfe.obj""#);
        }
        assert_eq!(escape_controls("a\nb"), r"a\nb");
        assert_eq!(escape_controls("plain"), "plain");
    }

    #[test]
    fn a_failed_write_is_an_error_value() {
        struct Full;
        impl Write for Full {
            fn write(&mut self, _: &[u8]) -> io::Result<usize> {
                Err(io::Error::from(io::ErrorKind::StorageFull))
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let mut out = Out::new(Full);
        let e = out.line("x").expect_err("full");
        assert_eq!(e.0.kind(), io::ErrorKind::StorageFull);
        assert!(
            e.to_string()
                .starts_with("cannot write to standard output: ")
        );
        let mut out = Out::new(Vec::new());
        out.line(format_args!("{}-{}", 1, 2)).expect("vec");
        assert_eq!(out.into_inner(), b"1-2\n");
    }
}

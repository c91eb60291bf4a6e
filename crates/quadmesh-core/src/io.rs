//! Reading and writing OBJ and OFF, plain or gzip-compressed.
//!
//! The readers stream: a file (through a gzip decoder when it starts with the
//! gzip magic bytes, whatever its name) is read a buffer at a time and parsed
//! a line at a time, so reading holds the polygon soup and one line, never
//! the whole text. [`ReadLimits`] caps the inflated bytes and the element
//! counts (see there for the defaults, and [`ReadLimits::from_env`] for the
//! environment variables that raise them); crossing one is
//! [`MeshError::LimitExceeded`], naming the file, the line, the limit and
//! the option that raises it. Only regular files (after following links) are
//! opened: a FIFO or a device is [`MeshError::NotAFile`]. Every error names
//! its file and line.
//!
//! The OBJ reader accepts `v`, `f` with `v`, `v/vt`, `v//vn`, `v/vt/vn`
//! corners, negative (relative) indices, comments, and ignores other
//! statements (`vt`, `vn`, `o`, `g`, `s`, `usemtl`, ...).
//!
//! ## Why not tobj
//! tobj (a dependency of the tests only) is used as an oracle, not as the
//! reader, for two reasons: it reports no line numbers, so an error could not
//! name the offending line; and it splits the file into one model per `o`/`g`
//! group, each with its own vertex list, so vertices shared between groups
//! are duplicated and the mesh falls apart into pieces along group borders.
//! Our reader keeps one vertex index space for the whole file. The test
//! `tests/tobj_oracle.rs` checks that both agree on face arities and corner
//! positions for files without groups.
//!
//! ## OFF
//! The header may be `OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF` (and the like),
//! with the counts on the same line or the next; `4OFF`, `nOFF` and
//! `OFF BINARY` are refused. `#` starts a comment to the end of the line;
//! blank lines are skipped anywhere. A vertex is one line: its first three
//! values are the coordinates, the rest (colours, normals) is ignored. A face
//! starts on a new line with its corner count `n`; its `n` corners are the
//! next whitespace-separated values, and may continue on the following lines
//! (as libigl reads them). Values after the last corner on the face's first
//! line (a colour) are ignored; a continuation line must hold no more values
//! than the corners still missing, otherwise it is the next face and the
//! error says how many corners the face announced and how many it listed
//! ([`ParseError::FaceCornerCount`]). Anything after the last face is not
//! parsed (but must still be text).

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::build::{BuildOptions, LoadReport, PolygonSoup};
use crate::error::{MeshError, NotTextReason, ParseError, ReadLimit, Source};
use crate::mesh::Mesh;

/// The environment variable that sets [`ReadLimits::max_bytes`] and
/// [`ReadLimits::max_line_bytes`] ([`ReadLimits::with_max_bytes`]) for every
/// reader that takes no explicit limits (see [`ReadLimits::from_env`]).
pub const ENV_MAX_BYTES: &str = "QUADMESH_MAX_MESH_BYTES";
/// The environment variable that sets the element limits
/// ([`ReadLimits::with_max_elements`]) for every reader that takes no
/// explicit limits.
pub const ENV_MAX_ELEMENTS: &str = "QUADMESH_MAX_MESH_ELEMENTS";

/// How much a mesh file may hold before reading stops with
/// [`MeshError::LimitExceeded`].
///
/// The readers stream: plain and gzip files are read (and inflated) a buffer
/// at a time and parsed line by line, so memory while reading is the polygon
/// soup itself plus one line, never the whole text. These limits bound what
/// a hostile or broken file can make the reader hold: a gzip bomb stops at
/// `max_bytes` of inflated text, and an OFF header's counts are checked
/// before anything is allocated (nothing is ever preallocated beyond what the
/// input's size can hold).
///
/// The defaults are generous for real data: 1 GiB of text is about 12 to 16
/// million quads as OBJ (a soup of about 1 GiB and a mesh of about 1.5 GiB);
/// 64 MiB in one line (a face of a million `v/vt/vn` corners is under 32
/// MiB); 50 million vertices or faces; a million corners in one face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadLimits {
    /// Bytes of text, counted after decompression (default 1 GiB).
    pub max_bytes: u64,
    /// Bytes of one line, its ending included (default 64 MiB): the reader
    /// holds one line at a time, so this bounds a file of one endless line.
    pub max_line_bytes: u64,
    /// Vertices, read or announced by an OFF header (default 50,000,000).
    pub max_vertices: u64,
    /// Faces, read or announced (default 50,000,000).
    pub max_faces: u64,
    /// Corners of one face, read or announced (default 1,048,576).
    pub max_face_corners: u64,
}

impl Default for ReadLimits {
    fn default() -> Self {
        ReadLimits {
            max_bytes: 1 << 30,
            max_line_bytes: 1 << 26,
            max_vertices: 50_000_000,
            max_faces: 50_000_000,
            max_face_corners: 1 << 20,
        }
    }
}

impl ReadLimits {
    /// No limits (for trusted input).
    pub fn unlimited() -> Self {
        ReadLimits {
            max_bytes: u64::MAX,
            max_line_bytes: u64::MAX,
            max_vertices: u64::MAX,
            max_faces: u64::MAX,
            max_face_corners: u64::MAX,
        }
    }
    /// These limits with the text limit and the line limit set to `n`: the
    /// meaning of `QUADMESH_MAX_MESH_BYTES`.
    pub fn with_max_bytes(self, n: u64) -> Self {
        ReadLimits {
            max_bytes: n,
            max_line_bytes: n,
            ..self
        }
    }
    /// These limits with every element limit (vertices, faces, corners of a
    /// face) set to `n`: the meaning of
    /// `QUADMESH_MAX_MESH_ELEMENTS`.
    pub fn with_max_elements(self, n: u64) -> Self {
        ReadLimits {
            max_vertices: n,
            max_faces: n,
            max_face_corners: n,
            ..self
        }
    }
    /// The defaults, with `QUADMESH_MAX_MESH_BYTES` (a byte count, see
    /// [`ReadLimits::parse_count`]) and `QUADMESH_MAX_MESH_ELEMENTS` applied
    /// when set. This is the one place the environment is read; the readers
    /// without explicit limits ([`read_mesh`], [`read_mesh_with`],
    /// [`read_soup`]) use it, so a user can raise the limits for every
    /// command and library call at once.
    pub fn from_env() -> Result<Self, MeshError> {
        let mut limits = ReadLimits::default();
        let get = |var: &'static str| -> Result<Option<u64>, MeshError> {
            let Some(value) = std::env::var_os(var) else {
                return Ok(None);
            };
            let text = value.to_string_lossy();
            ReadLimits::parse_count(&text)
                .map(Some)
                .ok_or_else(|| MeshError::BadLimitSetting {
                    var,
                    value: text.chars().take(40).collect(),
                })
        };
        if let Some(n) = get(ENV_MAX_BYTES)? {
            limits = limits.with_max_bytes(n);
        }
        if let Some(n) = get(ENV_MAX_ELEMENTS)? {
            limits = limits.with_max_elements(n);
        }
        Ok(limits)
    }
    /// Makes `limits` the limits of every reader that takes no explicit limits, in this
    /// process, in place of [`ReadLimits::from_env`] (a program's command-line options, e.g.
    /// `quadmesh --max-mesh-bytes`); `None` goes back to the environment. This is a setting
    /// of the process, not a global mutable mesh state: readers given explicit limits
    /// ([`read_mesh_with_limits`], [`read_soup_with_limits`]) never look at it.
    pub fn set_process_default(limits: Option<ReadLimits>) {
        *PROCESS_LIMITS
            .write()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = limits;
    }
    /// The limits of the readers that take none: those of
    /// [`ReadLimits::set_process_default`] when set, else [`ReadLimits::from_env`].
    pub fn current() -> Result<Self, MeshError> {
        let set = *PROCESS_LIMITS
            .read()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        set.map_or_else(ReadLimits::from_env, Ok)
    }
    /// Parse a count for a limit: digits with an optional binary suffix `K`,
    /// `M`, `G` or `T` (any case, optionally followed by `iB` or `B`), e.g.
    /// `2000000`, `512M`, `2GiB`. `None` for anything else or on overflow.
    pub fn parse_count(text: &str) -> Option<u64> {
        let t = text.trim();
        let digits_end = t.find(|c: char| !c.is_ascii_digit()).unwrap_or(t.len());
        let (digits, suffix) = t.split_at(digits_end);
        let n: u64 = digits.parse().ok()?;
        let shift = match suffix.to_ascii_lowercase().as_str() {
            "" | "b" => 0,
            "k" | "kb" | "kib" => 10,
            "m" | "mb" | "mib" => 20,
            "g" | "gb" | "gib" => 30,
            "t" | "tb" | "tib" => 40,
            _ => return None,
        };
        n.checked_mul(1u64 << shift)
    }
}

/// [`ReadLimits::set_process_default`].
static PROCESS_LIMITS: std::sync::RwLock<Option<ReadLimits>> = std::sync::RwLock::new(None);

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ.
    Obj,
    /// Object File Format.
    Off,
}

impl MeshFormat {
    /// The format and whether it is gzip-compressed, from a file name
    /// (`.obj`, `.off`, `.obj.gz`, `.off.gz`, any case; the rest of the name
    /// may be any bytes, UTF-8 or not).
    pub fn from_path(path: &Path) -> Option<(MeshFormat, bool)> {
        let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
        let (stem, gz) = match name.strip_suffix(".gz") {
            Some(s) => (s.to_string(), true),
            None => (name, false),
        };
        if stem.ends_with(".obj") {
            Some((MeshFormat::Obj, gz))
        } else if stem.ends_with(".off") {
            Some((MeshFormat::Off, gz))
        } else {
            None
        }
    }
}

/// Buffer size of the streaming readers.
const BUF: usize = 1 << 16;

/// The text of a mesh, one line at a time, from any byte stream (a file, a
/// gzip decoder over one, or a string), counting bytes against
/// [`ReadLimits::max_bytes`] and checking that the text is text.
///
/// Errors keep the priority the whole-file reader had: a broken gzip stream
/// beats a NUL byte, which beats invalid UTF-8, which beats a parse error
/// (whichever comes first in the file). So after the parser stops, [`finish`]
/// reads the rest of the stream (a buffer at a time, in constant memory, up
/// to the byte limit) looking for those.
///
/// [`finish`]: LineReader::finish
pub(crate) struct LineReader<'a> {
    inner: Box<dyn BufRead + 'a>,
    /// The current line, with its ending; `range` is its text without it.
    line: String,
    range: (usize, usize),
    /// Lines returned so far (the number of the current line).
    line_no: usize,
    /// Bytes consumed before the current line.
    offset: u64,
    max_bytes: u64,
    max_line_bytes: u64,
    /// Whether the bytes come through a gzip decoder (its errors are
    /// [`NotTextReason::BadGzip`], not I/O errors).
    gz: bool,
    /// Whether to check for NUL bytes (not for a caller's `&str`).
    check_text: bool,
    at: &'a Source,
    path: PathBuf,
    /// First NUL byte and first invalid UTF-8 seen, as byte offsets.
    nul: Option<u64>,
    bad_utf8: Option<u64>,
    /// The stream failed: a broken gzip stream or an I/O error.
    failed: Option<MeshError>,
    /// Incomplete UTF-8 sequence carried between [`finish`] chunks.
    carry: Vec<u8>,
}

impl<'a> LineReader<'a> {
    fn new(inner: Box<dyn BufRead + 'a>, gz: bool, at: &'a Source, limits: &ReadLimits) -> Self {
        LineReader {
            inner,
            line: String::new(),
            range: (0, 0),
            line_no: 0,
            offset: 0,
            max_bytes: limits.max_bytes,
            max_line_bytes: limits.max_line_bytes,
            gz,
            check_text: true,
            at,
            path: at.path.clone().unwrap_or_default(),
            nul: None,
            bad_utf8: None,
            failed: None,
            carry: Vec::new(),
        }
    }

    fn stream_error(&self, source: std::io::Error) -> MeshError {
        use std::io::ErrorKind::{InvalidData, InvalidInput, UnexpectedEof};
        if self.gz && matches!(source.kind(), InvalidData | InvalidInput | UnexpectedEof) {
            MeshError::NotText {
                path: self.path.clone(),
                reason: NotTextReason::BadGzip,
            }
        } else {
            MeshError::Io {
                path: self.path.clone(),
                source,
            }
        }
    }

    fn too_many_bytes(&self, line: Option<usize>) -> MeshError {
        MeshError::LimitExceeded {
            at: self.at.at_line(line),
            limit: ReadLimit::Bytes,
            max: self.max_bytes,
            announced: None,
        }
    }

    /// A placeholder error that stops the parser; [`finish`] replaces it
    /// with the real one.
    ///
    /// [`finish`]: LineReader::finish
    fn not_text(&self) -> MeshError {
        MeshError::NotText {
            path: self.path.clone(),
            reason: NotTextReason::BadGzip,
        }
    }

    /// Move to the next line; its 1-based number, or `None` at the end of
    /// the text. [`LineReader::text`] is then the line without its ending.
    pub(crate) fn advance(&mut self) -> Result<Option<usize>, MeshError> {
        if self.failed.is_some() || self.nul.is_some() || self.bad_utf8.is_some() {
            return Err(self.not_text());
        }
        let mut buf = std::mem::take(&mut self.line).into_bytes();
        self.offset += buf.len() as u64;
        buf.clear();
        self.range = (0, 0);
        // One byte past a limit tells "exactly at the limit" from "over".
        let room = self
            .max_bytes
            .saturating_sub(self.offset)
            .min(self.max_line_bytes)
            .saturating_add(1);
        let res = (&mut self.inner).take(room).read_until(b'\n', &mut buf);
        if let Err(e) = res {
            self.failed = Some(self.stream_error(e));
            return Err(self.not_text());
        }
        if buf.is_empty() {
            return Ok(None);
        }
        self.line_no += 1;
        if self.offset + buf.len() as u64 > self.max_bytes {
            return Err(self.too_many_bytes(Some(self.line_no)));
        }
        if buf.len() as u64 > self.max_line_bytes {
            return Err(MeshError::LimitExceeded {
                at: self.at.at_line(Some(self.line_no)),
                limit: ReadLimit::LineBytes,
                max: self.max_line_bytes,
                announced: None,
            });
        }
        if self.check_text
            && let Some(k) = buf.iter().position(|&b| b == 0)
        {
            self.nul = Some(self.offset + k as u64);
            self.offset += buf.len() as u64;
            return Err(self.not_text());
        }
        let len = buf.len();
        self.line = match String::from_utf8(buf) {
            Ok(t) => t,
            Err(e) => {
                self.bad_utf8 = Some(self.offset + e.utf8_error().valid_up_to() as u64);
                self.offset += len as u64;
                return Err(self.not_text());
            }
        };
        let mut end = self.line.len();
        if self.line.ends_with('\n') {
            end -= 1;
            if self.line[..end].ends_with('\r') {
                end -= 1;
            }
        }
        let start = if self.line_no == 1 && self.line.starts_with('\u{feff}') {
            '\u{feff}'.len_utf8()
        } else {
            0
        };
        self.range = (start, end);
        Ok(Some(self.line_no))
    }

    /// The current line, without its line ending.
    pub(crate) fn text(&self) -> &str {
        &self.line[self.range.0..self.range.1]
    }

    /// The parser's result, or the error that takes priority over it: reads
    /// the rest of the stream for a gzip error, a NUL byte or invalid UTF-8.
    pub(crate) fn finish<T>(mut self, parsed: Result<T, MeshError>) -> Result<T, MeshError> {
        if matches!(parsed, Err(MeshError::LimitExceeded { .. })) {
            return parsed;
        }
        let mut limit_hit = false;
        if self.failed.is_none() {
            // (Empty after a NUL or invalid UTF-8, whose line is counted.)
            self.offset += self.line.len() as u64;
            self.line = String::new();
            loop {
                let chunk = match self.inner.fill_buf() {
                    Ok(c) => c,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    Err(e) => {
                        self.failed = Some(self.stream_error(e));
                        break;
                    }
                };
                if chunk.is_empty() {
                    if self.check_text && self.bad_utf8.is_none() && !self.carry.is_empty() {
                        self.bad_utf8 = Some(self.offset - self.carry.len() as u64);
                    }
                    break;
                }
                let n = chunk.len();
                if self.offset + n as u64 > self.max_bytes {
                    limit_hit = true;
                    break;
                }
                if self.check_text {
                    if self.nul.is_none()
                        && let Some(k) = chunk.iter().position(|&b| b == 0)
                    {
                        self.nul = Some(self.offset + k as u64);
                    }
                    if self.bad_utf8.is_none() {
                        // Validate carry + chunk; keep an incomplete tail.
                        let base = self.offset - self.carry.len() as u64;
                        let mut data = std::mem::take(&mut self.carry);
                        data.extend_from_slice(chunk);
                        match std::str::from_utf8(&data) {
                            Ok(_) => {}
                            Err(e) if e.error_len().is_none() => {
                                self.carry = data[e.valid_up_to()..].to_vec();
                            }
                            Err(e) => self.bad_utf8 = Some(base + e.valid_up_to() as u64),
                        }
                    }
                }
                self.offset += n as u64;
                self.inner.consume(n);
            }
        }
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        let not_text = |reason| MeshError::NotText {
            path: self.path.clone(),
            reason,
        };
        if let Some(offset) = self.nul {
            return Err(not_text(NotTextReason::NulByte {
                offset: offset as usize,
            }));
        }
        if let Some(offset) = self.bad_utf8 {
            return Err(not_text(NotTextReason::InvalidUtf8 {
                offset: offset as usize,
            }));
        }
        match parsed {
            Ok(_) if limit_hit => Err(self.too_many_bytes(None)),
            other => other,
        }
    }
}

/// Whether `path` may be read as a mesh file: a regular file after following links. Opening
/// a FIFO blocks until a writer comes, and a device (`/dev/zero`) never ends, so every reader
/// (and every caller that reads a mesh file's bytes itself) checks this first.
///
/// # Errors
/// [`MeshError::IsDirectory`] for a folder, [`MeshError::NotAFile`] for a FIFO, device or
/// socket, [`MeshError::Io`] when its metadata cannot be read.
pub fn check_regular_file(path: &Path) -> Result<(), MeshError> {
    let meta = std::fs::metadata(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if meta.is_dir() {
        return Err(MeshError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    if !meta.is_file() {
        return Err(MeshError::NotAFile {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// Open `path` as a stream of mesh text: checks the name, then opens it as
/// [`open_lines`] does.
fn open_text<'a>(
    path: &Path,
    at: &'a Source,
    limits: &ReadLimits,
) -> Result<(LineReader<'a>, MeshFormat, Option<u64>), MeshError> {
    let Some((format, _)) = MeshFormat::from_path(path) else {
        if path.is_dir() {
            return Err(MeshError::IsDirectory {
                path: path.to_path_buf(),
            });
        }
        return Err(MeshError::UnknownFormat {
            path: path.to_path_buf(),
        });
    };
    let (reader, size) = open_lines(path, at, limits)?;
    Ok((reader, format, size))
}

/// Open `path` (whatever its name) as a stream of text lines: checks that it
/// is a regular file and the size of a plain file against the byte limit;
/// gzip (by its magic bytes) is inflated as it is read. The one opening of
/// text files of this crate: meshes and label files ([`crate::labels`]).
/// Returns the reader and the size of a plain file.
pub(crate) fn open_lines<'a>(
    path: &Path,
    at: &'a Source,
    limits: &ReadLimits,
) -> Result<(LineReader<'a>, Option<u64>), MeshError> {
    check_regular_file(path)?;
    let io = |source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(io)?;
    let len = file.metadata().map(|m| m.len()).ok();
    let mut file = BufReader::with_capacity(BUF, file);
    let gz = file.fill_buf().map_err(io)?.starts_with(&[0x1f, 0x8b]);
    if gz {
        let decoder = flate2::bufread::MultiGzDecoder::new(file);
        let reader = LineReader::new(
            Box::new(BufReader::with_capacity(BUF, decoder)),
            true,
            at,
            limits,
        );
        Ok((reader, None))
    } else {
        if let Some(n) = len
            && n > limits.max_bytes
        {
            return Err(MeshError::LimitExceeded {
                at: at.clone(),
                limit: ReadLimit::Bytes,
                max: limits.max_bytes,
                announced: None,
            });
        }
        Ok((LineReader::new(Box::new(file), false, at, limits), len))
    }
}

/// Read a file into a polygon soup (no topology validation yet), with the
/// limits of [`ReadLimits::current`].
pub fn read_soup(path: impl AsRef<Path>) -> Result<PolygonSoup, MeshError> {
    read_soup_with_limits(path, &ReadLimits::current()?)
}

/// Read a file into a polygon soup within explicit limits.
pub fn read_soup_with_limits(
    path: impl AsRef<Path>,
    limits: &ReadLimits,
) -> Result<PolygonSoup, MeshError> {
    let path = path.as_ref();
    let src = Source::file(path);
    let (mut reader, format, size) = open_text(path, &src, limits)?;
    let parsed = match format {
        MeshFormat::Obj => obj_soup(&mut reader, &src, limits),
        MeshFormat::Off => off_soup(&mut reader, &src, limits, size),
    };
    let mut soup = reader.finish(parsed)?;
    soup.path = Some(path.to_path_buf());
    Ok(soup)
}

/// Read and validate a pure-quad mesh from `.obj`, `.off`, `.obj.gz` or
/// `.off.gz`, with the limits of [`ReadLimits::current`].
pub fn read_mesh(path: impl AsRef<Path>) -> Result<Mesh, MeshError> {
    read_mesh_with(path, &BuildOptions::default()).map(|(m, _)| m)
}

/// Read and validate a mesh with explicit options, and the limits of
/// [`ReadLimits::current`]; also returns the load report.
pub fn read_mesh_with(
    path: impl AsRef<Path>,
    opts: &BuildOptions,
) -> Result<(Mesh, LoadReport), MeshError> {
    read_mesh_with_limits(path, opts, &ReadLimits::current()?)
}

/// Read and validate a mesh with explicit options and limits; also returns
/// the load report.
pub fn read_mesh_with_limits(
    path: impl AsRef<Path>,
    opts: &BuildOptions,
    limits: &ReadLimits,
) -> Result<(Mesh, LoadReport), MeshError> {
    let soup = read_soup_with_limits(path, limits)?;
    Mesh::from_soup(&soup, opts)
}

fn bad_number(at: &Source, line: usize, token: &str) -> MeshError {
    MeshError::Parse {
        at: at.at_line(Some(line)),
        kind: ParseError::BadNumber {
            token: token.chars().take(40).collect(),
        },
    }
}

fn parse_f64(at: &Source, line: usize, token: &str) -> Result<f64, MeshError> {
    token
        .parse::<f64>()
        .map_err(|_| bad_number(at, line, token))
}

fn over_limit(at: &Source, line: usize, limit: ReadLimit, max: u64) -> MeshError {
    MeshError::LimitExceeded {
        at: at.at_line(Some(line)),
        limit,
        max,
        announced: None,
    }
}

/// Make room for one more element, growing by doubling but never past `max`
/// elements (a limit or an OFF header's count): the soup's arrays then never
/// hold more than twice what was read, nor more than the limit allows.
fn room_for_one<T>(v: &mut Vec<T>, max: u64) {
    if v.len() == v.capacity() {
        let len = v.len();
        let left = usize::try_from(max)
            .unwrap_or(usize::MAX)
            .saturating_sub(len);
        v.reserve_exact(len.max(1024).min(left).max(1));
    }
}

fn push_vertex(soup: &mut PolygonSoup, xyz: [f64; 3], line: usize, max: u64) {
    room_for_one(&mut soup.positions, max);
    room_for_one(&mut soup.vertex_lines, max);
    soup.positions.push(DVec3::from_array(xyz));
    soup.vertex_lines.push(line as u32);
}

fn push_face(soup: &mut PolygonSoup, corners: &[u32], line: usize, max: u64) {
    room_for_one(&mut soup.offsets, max.saturating_add(1));
    room_for_one(&mut soup.face_lines, max);
    soup.push_face(corners);
    soup.face_lines.push(line as u32);
}

/// A reader over text already in memory (no NUL check: a `&str` is text).
pub(crate) fn str_reader<'a>(text: &'a str, at: &'a Source, limits: &ReadLimits) -> LineReader<'a> {
    let mut r = LineReader::new(Box::new(text.as_bytes()), false, at, limits);
    r.check_text = false;
    r
}

/// Parse OBJ text with the default [`ReadLimits`]. `at` names the file for
/// errors. A leading byte-order mark is skipped.
pub fn parse_obj(text: &str, at: &Source) -> Result<PolygonSoup, MeshError> {
    let limits = ReadLimits::default();
    let mut reader = str_reader(text, at, &limits);
    let parsed = obj_soup(&mut reader, at, &limits);
    reader.finish(parsed)
}

fn obj_soup(
    lines: &mut LineReader<'_>,
    at: &Source,
    limits: &ReadLimits,
) -> Result<PolygonSoup, MeshError> {
    let mut soup = PolygonSoup::new();
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    while let Some(line_no) = lines.advance()? {
        let raw_line = lines.text();
        let line = match raw_line.find('#') {
            Some(k) => &raw_line[..k],
            None => raw_line,
        };
        let mut tok = line.split_ascii_whitespace();
        match tok.next() {
            Some("v") => {
                let mut xyz = [0.0f64; 3];
                let mut found = 0;
                for t in tok.by_ref().take(3) {
                    xyz[found] = parse_f64(at, line_no, t)?;
                    found += 1;
                }
                if found < 3 {
                    return Err(MeshError::Parse {
                        at: at.at_line(Some(line_no)),
                        kind: ParseError::MissingCoordinate { found },
                    });
                }
                if soup.positions.len() as u64 >= limits.max_vertices {
                    let max = limits.max_vertices;
                    return Err(over_limit(at, line_no, ReadLimit::Vertices, max));
                }
                push_vertex(&mut soup, xyz, line_no, limits.max_vertices);
            }
            Some("f") => {
                corners.clear();
                for t in tok {
                    let first = t.split('/').next().unwrap_or("");
                    let idx: i64 = first.parse().map_err(|_| bad_number(at, line_no, t))?;
                    let seen = soup.positions.len();
                    let resolved = if idx > 0 {
                        idx - 1
                    } else if idx < 0 {
                        let r = seen as i64 + idx;
                        if r < 0 {
                            return Err(MeshError::Parse {
                                at: at.at_line(Some(line_no)),
                                kind: ParseError::RelativeIndexOutOfRange { index: idx, seen },
                            });
                        }
                        r
                    } else {
                        return Err(MeshError::Parse {
                            at: at.at_line(Some(line_no)),
                            kind: ParseError::ZeroIndex,
                        });
                    };
                    if corners.len() as u64 >= limits.max_face_corners {
                        let max = limits.max_face_corners;
                        return Err(over_limit(at, line_no, ReadLimit::FaceCorners, max));
                    }
                    // Out-of-range positive indices are reported by validation
                    // (it names the face); clamp absurd values to u32::MAX - 1.
                    corners.push(resolved.min(u32::MAX as i64 - 1) as u32);
                }
                if corners.len() < 3 {
                    return Err(MeshError::Parse {
                        at: at.at_line(Some(line_no)),
                        kind: ParseError::TooFewCorners {
                            corners: corners.len(),
                        },
                    });
                }
                if soup.num_faces() as u64 >= limits.max_faces {
                    let max = limits.max_faces;
                    return Err(over_limit(at, line_no, ReadLimit::Faces, max));
                }
                push_face(&mut soup, &corners, line_no, limits.max_faces);
            }
            _ => {}
        }
    }
    soup.path = at.path.clone();
    Ok(soup)
}

/// Parse OFF text with the default [`ReadLimits`] (see the module docs for
/// the accepted forms). A leading byte-order mark is skipped.
pub fn parse_off(text: &str, at: &Source) -> Result<PolygonSoup, MeshError> {
    let limits = ReadLimits::default();
    let mut reader = str_reader(text, at, &limits);
    let parsed = off_soup(&mut reader, at, &limits, Some(text.len() as u64));
    reader.finish(parsed)
}

/// The part of a line before any comment, trimmed, as a byte range.
fn content_range(line: &str) -> (usize, usize) {
    let line = match line.find('#') {
        Some(k) => &line[..k],
        None => line,
    };
    let start = line.len() - line.trim_start().len();
    (start, line.trim_end().len().max(start))
}

/// Move to the next line with something on it besides a comment; its number
/// and that content, trimmed.
fn next_content<'r>(lines: &'r mut LineReader<'_>) -> Result<Option<(usize, &'r str)>, MeshError> {
    loop {
        let Some(l) = lines.advance()? else {
            return Ok(None);
        };
        let (s, e) = content_range(lines.text());
        if s < e {
            return Ok(Some((l, &lines.text()[s..e])));
        }
    }
}

/// Fewest bytes of OFF text a vertex (`0 0 0\n`) and a face (`3 0 1 2\n`)
/// take: an announced count is only preallocated as far as the input could
/// hold it.
const MIN_VERTEX_BYTES: u64 = 6;
const MIN_FACE_BYTES: u64 = 8;
/// Preallocation when the input's size is unknown (gzip).
const UNKNOWN_SIZE_RESERVE: u64 = 1 << 16;

fn off_soup(
    lines: &mut LineReader<'_>,
    at: &Source,
    limits: &ReadLimits,
    size: Option<u64>,
) -> Result<PolygonSoup, MeshError> {
    let (nv_tok, nf_tok, counts_line) = off_header(lines, at)?;
    let parse_count = |t: &str, limit, max| -> Result<u64, MeshError> {
        let n: u64 = t.parse().map_err(|_| bad_number(at, counts_line, t))?;
        if n > max {
            return Err(MeshError::LimitExceeded {
                at: at.at_line(Some(counts_line)),
                limit,
                max,
                announced: Some(n),
            });
        }
        Ok(n)
    };
    let nv = parse_count(&nv_tok, ReadLimit::Vertices, limits.max_vertices)?;
    let nf = parse_count(&nf_tok, ReadLimit::Faces, limits.max_faces)?;
    // Preallocate no more than the input can hold.
    let room = |per: u64| size.map_or(UNKNOWN_SIZE_RESERVE, |s| s / per) as usize;
    let mut soup = PolygonSoup::new();
    let nv_res = (nv as usize).min(room(MIN_VERTEX_BYTES));
    soup.positions.reserve_exact(nv_res);
    soup.vertex_lines.reserve_exact(nv_res);
    off_vertices(lines, at, &mut soup, nv)?;
    let nf_res = (nf as usize).min(room(MIN_FACE_BYTES));
    soup.offsets.reserve_exact(nf_res);
    soup.face_lines.reserve_exact(nf_res);
    soup.corners.reserve_exact(nf_res.saturating_mul(3));
    off_faces(lines, at, limits, &mut soup, nf)?;
    soup.path = at.path.clone();
    Ok(soup)
}

/// The OFF header: the keyword line (3-D text OFF only) and the counts, which may stand on
/// the keyword's line or the next one: the vertex and face count tokens and the counts' line.
fn off_header(
    lines: &mut LineReader<'_>,
    at: &Source,
) -> Result<(String, String, usize), MeshError> {
    let header_err = |line, what| MeshError::Parse {
        at: at.at_line(line),
        kind: ParseError::BadHeader { what },
    };
    let Some((hl, first)) = next_content(lines)? else {
        return Err(header_err(None, "empty file, expected `OFF`"));
    };
    let keyword = first.split_ascii_whitespace().next().unwrap_or("");
    let Some(prefix) = keyword.strip_suffix("OFF") else {
        return Err(header_err(Some(hl), "first line must start with `OFF`"));
    };
    if !matches!(
        prefix,
        "" | "C" | "N" | "CN" | "NC" | "ST" | "STC" | "STN" | "STCN" | "STNC"
    ) {
        return Err(header_err(
            Some(hl),
            "only 3-D text OFF (OFF, COFF, NOFF, STOFF, ...) is supported",
        ));
    }
    let rest = &first[keyword.len()..];
    let mut counts: Vec<String> = rest.split_ascii_whitespace().map(String::from).collect();
    if counts.first().map(String::as_str) == Some("BINARY") {
        return Err(header_err(Some(hl), "binary OFF is not supported"));
    }
    let mut counts_line = hl;
    if counts.is_empty() {
        let Some((l, c)) = next_content(lines)? else {
            return Err(header_err(Some(hl), "missing counts line"));
        };
        counts_line = l;
        counts = c
            .split_ascii_whitespace()
            .take(2)
            .map(String::from)
            .collect();
    }
    if counts.len() < 2 {
        return Err(header_err(
            Some(counts_line),
            "counts line needs vertex and face counts",
        ));
    }
    let nf = counts.swap_remove(1);
    let nv = counts.swap_remove(0);
    Ok((nv, nf, counts_line))
}

/// The `nv` vertex lines of an OFF file (the first three values of each; colours after them
/// are ignored), into `soup`.
fn off_vertices(
    lines: &mut LineReader<'_>,
    at: &Source,
    soup: &mut PolygonSoup,
    nv: u64,
) -> Result<(), MeshError> {
    for k in 0..nv as usize {
        let Some((l, text)) = next_content(lines)? else {
            return Err(MeshError::Parse {
                at: at.at_line(None),
                kind: ParseError::UnexpectedEof {
                    expected: nv as usize,
                    found: k,
                    what: "vertices",
                },
            });
        };
        let mut xyz = [0.0f64; 3];
        let mut found = 0;
        for t in text.split_ascii_whitespace().take(3) {
            xyz[found] = parse_f64(at, l, t)?;
            found += 1;
        }
        if found < 3 {
            return Err(MeshError::Parse {
                at: at.at_line(Some(l)),
                kind: ParseError::MissingCoordinate { found },
            });
        }
        push_vertex(soup, xyz, l, nv);
    }
    Ok(())
}

/// The `nf` face lines of an OFF file (a corner count, then the corners, which may continue
/// on the next lines; values after them are ignored), into `soup`.
fn off_faces(
    lines: &mut LineReader<'_>,
    at: &Source,
    limits: &ReadLimits,
    soup: &mut PolygonSoup,
    nf: u64,
) -> Result<(), MeshError> {
    let mut corners = Vec::with_capacity(8);
    for k in 0..nf as usize {
        let Some((l, text)) = next_content(lines)? else {
            return Err(MeshError::Parse {
                at: at.at_line(None),
                kind: ParseError::UnexpectedEof {
                    expected: nf as usize,
                    found: k,
                    what: "faces",
                },
            });
        };
        let mut tok = text.split_ascii_whitespace();
        let n_tok = tok.next().unwrap_or("");
        let n: u64 = n_tok.parse().map_err(|_| bad_number(at, l, n_tok))?;
        if n > limits.max_face_corners {
            return Err(MeshError::LimitExceeded {
                at: at.at_line(Some(l)),
                limit: ReadLimit::FaceCorners,
                max: limits.max_face_corners,
                announced: Some(n),
            });
        }
        if n < 3 {
            return Err(MeshError::Parse {
                at: at.at_line(Some(l)),
                kind: ParseError::AnnouncedTooFewCorners { announced: n },
            });
        }
        corners.clear();
        let index = |t: &str, line| -> Result<u32, MeshError> {
            let i: u64 = t.parse().map_err(|_| bad_number(at, line, t))?;
            Ok(i.min(u32::MAX as u64 - 1) as u32)
        };
        // The corners on the face's own line; values after them (a colour)
        // are ignored.
        for t in tok.by_ref().take(n as usize) {
            corners.push(index(t, l)?);
        }
        // Faces may continue on the next lines (OFF is whitespace-separated;
        // libigl reads it so): each such line must hold no more values than
        // the corners still missing, else it is the next face.
        while (corners.len() as u64) < n {
            let short = |found, continued| MeshError::Parse {
                at: at.at_line(Some(l)),
                kind: ParseError::FaceCornerCount {
                    announced: n,
                    found,
                    continued,
                },
            };
            let found = corners.len();
            let Some((l2, more)) = next_content(lines)? else {
                return Err(short(found, false));
            };
            if more.split_ascii_whitespace().count() > n as usize - found {
                return Err(short(found, true));
            }
            for t in more.split_ascii_whitespace() {
                corners.push(index(t, l2)?);
            }
        }
        push_face(soup, &corners, l, nf);
    }
    Ok(())
}

fn write_err(path: &Path) -> impl Fn(std::io::Error) -> MeshError + '_ {
    move |source| MeshError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Write OBJ text (1-based indices; coordinates in Rust's shortest
/// round-trip form, so reading gives back the same bits) to a writer.
pub fn write_obj<W: Write>(mesh: &Mesh, out: &mut W) -> std::io::Result<()> {
    let (order, faces) = export_order(mesh);
    writeln!(
        out,
        "# quadmesh: {} vertices, {} faces",
        order.len(),
        faces.len()
    )?;
    for &v in &order {
        let p = mesh.positions()[v as usize];
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for f in &faces {
        out.write_all(b"f")?;
        for &c in f {
            write!(out, " {}", c + 1)?;
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}

/// Write OFF text to a writer.
pub fn write_off<W: Write>(mesh: &Mesh, out: &mut W) -> std::io::Result<()> {
    let (order, faces) = export_order(mesh);
    writeln!(out, "OFF")?;
    writeln!(out, "{} {} {}", order.len(), faces.len(), mesh.num_edges())?;
    for &v in &order {
        let p = mesh.positions()[v as usize];
        writeln!(out, "{} {} {}", p.x, p.y, p.z)?;
    }
    for f in &faces {
        write!(out, "{}", f.len())?;
        for &c in f {
            write!(out, " {c}")?;
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}

/// Live vertices in order, and face corner lists renumbered densely.
fn export_order(mesh: &Mesh) -> (Vec<u32>, Vec<Vec<u32>>) {
    let mut new_index = vec![u32::MAX; mesh.vertex_capacity()];
    let mut order = Vec::with_capacity(mesh.num_vertices());
    for v in mesh.vertices() {
        new_index[v.index()] = order.len() as u32;
        order.push(v.index() as u32);
    }
    let faces = mesh
        .faces()
        .map(|f| {
            mesh.face_vertices(f)
                .map(|v| new_index[v.index()])
                .collect()
        })
        .collect();
    (order, faces)
}

/// Write a mesh to a file, choosing the format (and gzip) from the extension.
/// The file is written to a temporary name and renamed, so a failure never
/// leaves a truncated mesh behind.
pub fn write_mesh(mesh: &Mesh, path: impl AsRef<Path>) -> Result<(), MeshError> {
    let path = path.as_ref();
    let Some((format, gz)) = MeshFormat::from_path(path) else {
        return Err(MeshError::UnknownFormat {
            path: path.to_path_buf(),
        });
    };
    let mut text = Vec::new();
    let res = match format {
        MeshFormat::Obj => write_obj(mesh, &mut text),
        MeshFormat::Off => write_off(mesh, &mut text),
    };
    res.map_err(write_err(path))?;
    let bytes = if gz {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(&text).map_err(write_err(path))?;
        enc.finish().map_err(write_err(path))?
    } else {
        text
    };
    write_atomic(path, &bytes).map_err(write_err(path))
}

/// Writes `bytes` to `path` through a temporary file beside it (named after the process and
/// thread, so concurrent writers never share one), flushed to disk, then renamed over `path`:
/// a reader sees the old file or the new one, never a part. A failed write or rename (a full
/// disk) removes the temporary file. The one atomic write of the workspace (meshes, run
/// folders, caches, benchmark reports).
///
/// # Errors
/// The I/O error of the write, flush or rename (callers name `path` in their message).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = tmp_path(path);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    // `ThreadId`'s Debug is `ThreadId(N)`: keep the digits only
    let thread: String = format!("{:?}", std::thread::current().id())
        .chars()
        .filter(char::is_ascii_digit)
        .collect();
    name.push(format!(".tmp{}-{thread}", std::process::id()));
    path.with_file_name(name)
}

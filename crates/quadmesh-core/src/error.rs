//! The one error type of mesh loading and construction.

use std::fmt;
use std::path::PathBuf;

/// Where an error was found: the file (if any) and the 1-based line (if known).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Source {
    /// The file being read, if the mesh came from a file.
    pub path: Option<PathBuf>,
    /// 1-based line number in that file, if known.
    pub line: Option<usize>,
}

impl Source {
    /// A source naming only a file.
    pub fn file(path: impl Into<PathBuf>) -> Self {
        Source {
            path: Some(path.into()),
            line: None,
        }
    }
    /// The same file at a given line.
    pub fn at_line(&self, line: Option<usize>) -> Self {
        Source {
            path: self.path.clone(),
            line,
        }
    }
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.path, self.line) {
            (Some(p), Some(l)) => write!(f, "{}:{}: ", p.display(), l),
            (Some(p), None) => write!(f, "{}: ", p.display()),
            (None, Some(l)) => write!(f, "line {l}: "),
            (None, None) => Ok(()),
        }
    }
}

/// Everything that can go wrong reading, building or writing a mesh.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be opened or read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The path is a directory.
    #[error("{}: is a directory, not a mesh file", path.display())]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },
    /// The file is not a text mesh (binary data, bad UTF-8, broken gzip).
    #[error("{}: not a text mesh file: {reason}", path.display())]
    NotText {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        reason: NotTextReason,
    },
    /// The path is not a regular file (after following links): a FIFO, a
    /// device or a socket.
    #[error("{}: not a regular file (a FIFO, device or socket); only regular files are read", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
    /// The file extension names no supported format.
    #[error("{}: unknown mesh format (expected .obj, .off, .obj.gz or .off.gz)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The text could not be parsed.
    #[error("{at}{kind}")]
    Parse {
        /// Where.
        at: Source,
        /// What.
        kind: ParseError,
    },
    /// The faces do not form a valid mesh.
    #[error("{at}{kind}")]
    Topology {
        /// Where (file and line of the offending face or vertex, when known).
        at: Source,
        /// What.
        kind: TopologyError,
    },
    /// The input is larger than a [`ReadLimits`](crate::ReadLimits) allows
    /// (decompressed bytes, vertices, faces or corners of one face). The
    /// message says which limit, its value and how to raise it.
    #[error("{at}{}", limit_message(*limit, *max, *announced))]
    LimitExceeded {
        /// The file, and the line where the limit was crossed (or the header
        /// line announcing too many elements).
        at: Source,
        /// Which limit.
        limit: ReadLimit,
        /// The limit's value.
        max: u64,
        /// The count a file header announced, when the limit was hit by an
        /// announcement rather than by reading that many.
        announced: Option<u64>,
    },
    /// An environment variable meant to raise a read limit holds no number.
    #[error("{var}={value:?} is not a count (expected e.g. 2000000000, 512M or 2G)")]
    BadLimitSetting {
        /// The variable.
        var: &'static str,
        /// Its value (at most 40 characters).
        value: String,
    },
    /// Writing a file failed.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
}

impl MeshError {
    /// The topology error, if this is one.
    pub fn topology(&self) -> Option<&TopologyError> {
        match self {
            MeshError::Topology { kind, .. } => Some(kind),
            _ => None,
        }
    }
    /// The parse error, if this is one.
    pub fn parse(&self) -> Option<&ParseError> {
        match self {
            MeshError::Parse { kind, .. } => Some(kind),
            _ => None,
        }
    }
    /// The line the error points at, if any.
    pub fn line(&self) -> Option<usize> {
        match self {
            MeshError::Parse { at, .. }
            | MeshError::Topology { at, .. }
            | MeshError::LimitExceeded { at, .. } => at.line,
            _ => None,
        }
    }
}

/// One of the limits of [`ReadLimits`](crate::ReadLimits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadLimit {
    /// Bytes of text (after decompression): `max_bytes`.
    Bytes,
    /// Bytes of one line: `max_line_bytes`.
    LineBytes,
    /// Vertices: `max_vertices`.
    Vertices,
    /// Faces: `max_faces`.
    Faces,
    /// Corners of one face: `max_face_corners`.
    FaceCorners,
}

impl ReadLimit {
    /// The environment variable that raises this limit for every reader
    /// (see [`ReadLimits::from_env`](crate::ReadLimits::from_env)).
    pub fn env_var(self) -> &'static str {
        match self {
            ReadLimit::Bytes | ReadLimit::LineBytes => crate::io::ENV_MAX_BYTES,
            _ => crate::io::ENV_MAX_ELEMENTS,
        }
    }
    /// The `quadmesh` command-line option that raises this limit (the program sets it with
    /// [`ReadLimits::set_process_default`](crate::ReadLimits::set_process_default)).
    pub fn option(self) -> &'static str {
        match self {
            ReadLimit::Bytes | ReadLimit::LineBytes => "--max-mesh-bytes",
            _ => "--max-mesh-elements",
        }
    }
    fn noun(self) -> &'static str {
        match self {
            ReadLimit::Bytes => "bytes of text",
            ReadLimit::LineBytes => "bytes in one line",
            ReadLimit::Vertices => "vertices",
            ReadLimit::Faces => "faces",
            ReadLimit::FaceCorners => "corners in one face",
        }
    }
}

fn limit_message(limit: ReadLimit, max: u64, announced: Option<u64>) -> String {
    let what = match (limit, announced) {
        (ReadLimit::FaceCorners, Some(n)) => {
            format!("a face's corner count {n} is too large (the limit is {max})")
        }
        (ReadLimit::Vertices, Some(n)) => {
            format!("the header's vertex count {n} is too large (the limit is {max})")
        }
        (ReadLimit::Faces, Some(n)) => {
            format!("the header's face count {n} is too large (the limit is {max})")
        }
        (ReadLimit::Bytes, _) => format!(
            "the mesh text is larger than the limit of {max} bytes (counted after decompression)"
        ),
        (ReadLimit::LineBytes, _) => format!("a line is longer than the limit of {max} bytes"),
        (ReadLimit::FaceCorners, None) => {
            format!("a face has more than the limit of {max} corners")
        }
        (_, None) => format!("more than the limit of {max} {}", limit.noun()),
    };
    format!(
        "{what}; raise it with quadmesh's option {} or the environment variable {} (a count, K/M/G/T allowed)",
        limit.option(),
        limit.env_var()
    )
}

/// Why a file is not a text mesh.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NotTextReason {
    /// A NUL byte at this byte offset.
    #[error("binary data (NUL byte at offset {offset})")]
    NulByte {
        /// Byte offset.
        offset: usize,
    },
    /// Invalid UTF-8 at this byte offset.
    #[error("invalid UTF-8 at byte offset {offset}")]
    InvalidUtf8 {
        /// Byte offset.
        offset: usize,
    },
    /// The gzip stream is corrupt or truncated.
    #[error("corrupt or truncated gzip stream")]
    BadGzip,
}

/// A problem in the text of an OBJ or OFF file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParseError {
    /// A token that should be a number is not.
    #[error("`{token}` is not a number")]
    BadNumber {
        /// The token (at most 40 characters).
        token: String,
    },
    /// A vertex line with fewer than 3 coordinates.
    #[error("vertex has {found} coordinates, expected 3")]
    MissingCoordinate {
        /// How many were found.
        found: usize,
    },
    /// OBJ index 0 (OBJ indices start at 1).
    #[error("face index 0 (OBJ indices start at 1)")]
    ZeroIndex,
    /// A negative (relative) OBJ index reaching before the first vertex.
    #[error("relative face index {index} reaches before the first vertex ({seen} vertices so far)")]
    RelativeIndexOutOfRange {
        /// The index as written.
        index: i64,
        /// Vertices defined before this line.
        seen: usize,
    },
    /// An OBJ face with fewer than 3 corners.
    #[error("face has {corners} corners; a face needs at least 3")]
    TooFewCorners {
        /// Corners found.
        corners: usize,
    },
    /// An OFF face announcing fewer than 3 corners.
    #[error("face announces {announced} corners; a face needs at least 3")]
    AnnouncedTooFewCorners {
        /// The count the face starts with.
        announced: u64,
    },
    /// An OFF face listing fewer corners than it announces: the file ends
    /// inside it, or it continues on a next line that does not complete it
    /// (that line holds more values than the corners still missing, so it is
    /// the next face). The error points at the face's first line.
    #[error(
        "face announces {announced} corners but lists {found}{}",
        if *continued { " (the next line does not complete it)" } else { " before the file ends" }
    )]
    FaceCornerCount {
        /// The count the face starts with.
        announced: u64,
        /// Corners listed (on its lines before the end or the next face).
        found: usize,
        /// Whether a next line was there but did not complete the face.
        continued: bool,
    },
    /// An OFF header that is missing or malformed.
    #[error("bad OFF header: {what}")]
    BadHeader {
        /// What was expected.
        what: &'static str,
    },
    /// The file ended before the counts in its header were read.
    #[error("file ends early: expected {expected} {what}, found {found}")]
    UnexpectedEof {
        /// Elements expected.
        expected: usize,
        /// Elements found.
        found: usize,
        /// Which elements.
        what: &'static str,
    },
}

/// A reason the given faces do not form a valid (pure-quad, manifold,
/// oriented) mesh. Face and vertex numbers are 0-based positions in the input
/// lists (the file's line is in the error's [`Source`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TopologyError {
    /// There are no faces.
    #[error("the mesh has no faces")]
    NoFaces,
    /// A caller's edge key ([`Mesh::from_keyed_soup`](crate::Mesh::from_keyed_soup)) is out
    /// of range, missing, or names another pair of vertices than it did before (when there
    /// are not as many keys as corners, `key` is the number given; when `num_keys` is more
    /// than 16 per corner, `num_keys`).
    #[error(
        "face {face}: edge key {key} is out of range, missing or on two different pairs of vertices"
    )]
    EdgeKey {
        /// Face number.
        face: usize,
        /// The key (or a count, see above).
        key: u64,
    },
    /// The mesh built from a caller's edge keys breaks an invariant
    /// ([`Mesh::from_keyed_soup`](crate::Mesh::from_keyed_soup)).
    #[error("the mesh breaks an invariant: {0}")]
    Invariant(crate::Violation),
    /// A face is not a quad.
    #[error("face {face} has {arity} corners, expected a quad (4)")]
    NonQuadFace {
        /// Face number.
        face: usize,
        /// Its number of corners.
        arity: usize,
    },
    /// A face with fewer than three corners.
    #[error("face {face} has {arity} corners; a face needs at least 3")]
    FaceTooSmall {
        /// Face number.
        face: usize,
        /// Its number of corners.
        arity: usize,
    },
    /// A face index names no vertex.
    #[error("face {face} uses vertex {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// Face number.
        face: usize,
        /// The index.
        index: u64,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} uses vertex {vertex} more than once")]
    RepeatedVertex {
        /// Face number.
        face: usize,
        /// The repeated vertex.
        vertex: usize,
    },
    /// Two faces with the same corners.
    #[error("face {face} repeats the corners of face {first}")]
    DuplicateFace {
        /// The later face.
        face: usize,
        /// The earlier face.
        first: usize,
    },
    /// An edge on more than two faces.
    #[error("edge ({a}, {b}) of face {face} is on more than two faces")]
    NonManifoldEdge {
        /// One endpoint.
        a: usize,
        /// The other endpoint.
        b: usize,
        /// The face that is one too many.
        face: usize,
    },
    /// Faces around a vertex form several fans.
    #[error("vertex {vertex} is non-manifold: its faces form {fans} separate fans")]
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
        /// Number of fans found (at least 2).
        fans: usize,
    },
    /// Two faces traverse a shared edge in the same direction.
    #[error(
        "inconsistent orientation: faces {first} and {face} both run edge ({a} -> {b}) the same way (use orient to repair)"
    )]
    InconsistentOrientation {
        /// Edge start.
        a: usize,
        /// Edge end.
        b: usize,
        /// The earlier face.
        first: usize,
        /// The later face.
        face: usize,
    },
    /// Orientation repair found a component that is not orientable.
    #[error(
        "face {face} is in a non-orientable component (e.g. a Moebius strip); it cannot be oriented"
    )]
    NonOrientable {
        /// A face of that component.
        face: usize,
    },
    /// The offsets of a hand-made [`PolygonSoup`](crate::PolygonSoup) do not
    /// start at 0, decrease, or run past its corner list.
    #[error("face {face}: the soup's face offsets are malformed")]
    BadFaceOffsets {
        /// The first face whose offsets are wrong.
        face: usize,
    },
    /// More vertices than 32-bit ids can name.
    #[error("{count} vertices are more than a mesh can index")]
    TooManyVertices {
        /// Number of vertices given.
        count: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFiniteCoordinate {
        /// The vertex.
        vertex: usize,
    },
}

//! Reading and writing OBJ and OFF, plain or gzip-compressed.
//!
//! The OBJ reader is line-aware so every error names its line; it accepts
//! `v`, `f` with `v`, `v/vt`, `v//vn`, `v/vt/vn` corners, negative (relative)
//! indices, comments, and ignores other statements (`vt`, `vn`, `o`, `g`,
//! `s`, `usemtl`, ...).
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
//! OFF: the header may be `OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF` (and the
//! like), with the counts on the same line or the next; extra values after
//! the three coordinates (colours, normals) and after a face's corners
//! (colours) are ignored. `4OFF`, `nOFF` and `OFF BINARY` are refused.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::build::{BuildOptions, LoadReport, PolygonSoup};
use crate::error::{MeshError, NotTextReason, ParseError, Source};
use crate::mesh::Mesh;

/// Largest element count a file header may announce (guards allocation).
const MAX_COUNT: u64 = 200_000_000;
/// Largest corner count an OFF face line may announce.
const MAX_FACE_CORNERS: u64 = 1 << 16;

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
    /// (`.obj`, `.off`, `.obj.gz`, `.off.gz`, any case).
    pub fn from_path(path: &Path) -> Option<(MeshFormat, bool)> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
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

fn read_text(path: &Path) -> Result<(String, MeshFormat), MeshError> {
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
    if path.is_dir() {
        return Err(MeshError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    let io = |source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    };
    let raw = std::fs::read(path).map_err(io)?;
    let bytes = if raw.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(raw.as_slice())
            .read_to_end(&mut out)
            .map_err(|_| MeshError::NotText {
                path: path.to_path_buf(),
                reason: NotTextReason::BadGzip,
            })?;
        out
    } else {
        raw
    };
    Ok((text_from_bytes(bytes, path)?, format))
}

fn text_from_bytes(bytes: Vec<u8>, path: &Path) -> Result<String, MeshError> {
    if let Some(offset) = bytes.iter().position(|&b| b == 0) {
        return Err(MeshError::NotText {
            path: path.to_path_buf(),
            reason: NotTextReason::NulByte { offset },
        });
    }
    String::from_utf8(bytes).map_err(|e| MeshError::NotText {
        path: path.to_path_buf(),
        reason: NotTextReason::InvalidUtf8 {
            offset: e.utf8_error().valid_up_to(),
        },
    })
}

/// Read a file into a polygon soup (no topology validation yet).
pub fn read_soup(path: impl AsRef<Path>) -> Result<PolygonSoup, MeshError> {
    let path = path.as_ref();
    let (text, format) = read_text(path)?;
    let src = Source::file(path);
    let mut soup = match format {
        MeshFormat::Obj => parse_obj(&text, &src)?,
        MeshFormat::Off => parse_off(&text, &src)?,
    };
    soup.path = Some(path.to_path_buf());
    Ok(soup)
}

/// Read and validate a pure-quad mesh from `.obj`, `.off`, `.obj.gz` or `.off.gz`.
pub fn read_mesh(path: impl AsRef<Path>) -> Result<Mesh, MeshError> {
    read_mesh_with(path, &BuildOptions::default()).map(|(m, _)| m)
}

/// Read and validate a mesh with explicit options; also returns the load report.
pub fn read_mesh_with(
    path: impl AsRef<Path>,
    opts: &BuildOptions,
) -> Result<(Mesh, LoadReport), MeshError> {
    let soup = read_soup(path)?;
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

/// Parse OBJ text. `at` names the file for errors. A leading byte-order
/// mark is skipped.
pub fn parse_obj(text: &str, at: &Source) -> Result<PolygonSoup, MeshError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut soup = PolygonSoup::new();
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    for (i, raw_line) in text.lines().enumerate() {
        let line_no = i + 1;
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
                if soup.positions.len() as u64 >= MAX_COUNT {
                    return Err(MeshError::Parse {
                        at: at.at_line(Some(line_no)),
                        kind: ParseError::CountTooLarge {
                            what: "vertex",
                            count: MAX_COUNT,
                        },
                    });
                }
                soup.positions.push(DVec3::from_array(xyz));
                soup.vertex_lines.push(line_no as u32);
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
                soup.push_face(&corners);
                soup.face_lines.push(line_no as u32);
            }
            _ => {}
        }
    }
    soup.path = at.path.clone();
    Ok(soup)
}

/// Parse OFF text (header `OFF`, counts line, vertices, faces `n i0 .. in-1`).
/// A leading byte-order mark is skipped.
pub fn parse_off(text: &str, at: &Source) -> Result<PolygonSoup, MeshError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // Tokens with their line numbers, comments removed.
    let mut lines = text.lines().enumerate().filter_map(|(i, l)| {
        let l = match l.find('#') {
            Some(k) => &l[..k],
            None => l,
        };
        let l = l.trim();
        (!l.is_empty()).then_some((i + 1, l))
    });
    let header_err = |line, what| MeshError::Parse {
        at: at.at_line(line),
        kind: ParseError::BadHeader { what },
    };
    let Some((hl, first)) = lines.next() else {
        return Err(header_err(None, "empty file, expected `OFF`"));
    };
    let mut counts_tokens: Vec<&str> = Vec::new();
    let mut counts_line = hl;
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
    counts_tokens.extend(first[keyword.len()..].split_ascii_whitespace());
    if counts_tokens.first() == Some(&"BINARY") {
        return Err(header_err(Some(hl), "binary OFF is not supported"));
    }
    if counts_tokens.is_empty() {
        let Some((l, c)) = lines.next() else {
            return Err(header_err(Some(hl), "missing counts line"));
        };
        counts_line = l;
        counts_tokens.extend(c.split_ascii_whitespace());
    }
    if counts_tokens.len() < 2 {
        return Err(header_err(
            Some(counts_line),
            "counts line needs vertex and face counts",
        ));
    }
    let parse_count = |t: &str, what| -> Result<usize, MeshError> {
        let n: u64 = t.parse().map_err(|_| bad_number(at, counts_line, t))?;
        if n > MAX_COUNT {
            return Err(MeshError::Parse {
                at: at.at_line(Some(counts_line)),
                kind: ParseError::CountTooLarge { what, count: n },
            });
        }
        Ok(n as usize)
    };
    let nv = parse_count(counts_tokens[0], "vertex")?;
    let nf = parse_count(counts_tokens[1], "face")?;
    let mut soup = PolygonSoup::new();
    soup.positions.reserve(nv.min(1 << 20));
    for k in 0..nv {
        let Some((l, text)) = lines.next() else {
            return Err(MeshError::Parse {
                at: at.at_line(None),
                kind: ParseError::UnexpectedEof {
                    expected: nv,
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
        soup.positions.push(DVec3::from_array(xyz));
        soup.vertex_lines.push(l as u32);
    }
    let mut corners = Vec::with_capacity(8);
    for k in 0..nf {
        let Some((l, text)) = lines.next() else {
            return Err(MeshError::Parse {
                at: at.at_line(None),
                kind: ParseError::UnexpectedEof {
                    expected: nf,
                    found: k,
                    what: "faces",
                },
            });
        };
        let mut tok = text.split_ascii_whitespace();
        let n_tok = tok.next().unwrap_or("");
        let n: u64 = n_tok.parse().map_err(|_| bad_number(at, l, n_tok))?;
        if n > MAX_FACE_CORNERS {
            return Err(MeshError::Parse {
                at: at.at_line(Some(l)),
                kind: ParseError::CountTooLarge {
                    what: "face corner",
                    count: n,
                },
            });
        }
        corners.clear();
        for t in tok.by_ref().take(n as usize) {
            let i: u64 = t.parse().map_err(|_| bad_number(at, l, t))?;
            corners.push(i.min(u32::MAX as u64 - 1) as u32);
        }
        if corners.len() < 3 || (corners.len() as u64) < n {
            return Err(MeshError::Parse {
                at: at.at_line(Some(l)),
                kind: ParseError::TooFewCorners {
                    corners: corners.len(),
                },
            });
        }
        soup.push_face(&corners);
        soup.face_lines.push(l as u32);
    }
    soup.path = at.path.clone();
    Ok(soup)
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
    let tmp = tmp_path(path);
    // A failed write (a full disk) must not leave a partial temporary file.
    std::fs::write(&tmp, &bytes).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        write_err(path)(e)
    })?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        write_err(path)(e)
    })
}

fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(format!(".tmp{}", std::process::id()));
    path.with_file_name(name)
}

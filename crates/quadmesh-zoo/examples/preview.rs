//! Render generated creatures to PNG images for a visual check.
//!
//! ```text
//! cargo run --release -p quadmesh-zoo --example preview -- OUT_DIR [COUNT] [quick]
//! ```
//!
//! Writes `OUT_DIR/<class>.png`: COUNT instances (default 4) of the class
//! side by side, faces flat-shaded and coloured by part, seen along -z, and
//! prints each instance's figures.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use quadmesh_zoo::{Part, ZooOptions, generate_instance};

const TILE: usize = 320;

fn colour(p: Part) -> [f64; 3] {
    match p {
        Part::Body => [0.85, 0.75, 0.55],
        Part::Head => [0.9, 0.3, 0.3],
        Part::Neck => [0.95, 0.6, 0.2],
        Part::Leg => [0.3, 0.5, 0.9],
        Part::Arm => [0.6, 0.3, 0.8],
        Part::Tail => [0.3, 0.8, 0.4],
        Part::Wing => [0.2, 0.8, 0.8],
        Part::Abdomen => [0.6, 0.6, 0.6],
    }
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "preview".into()));
    let count: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(4);
    let opts = if args.next().as_deref() == Some("quick") {
        ZooOptions::quick()
    } else {
        ZooOptions::default()
    };
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("{}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    for class in opts.classes.clone() {
        let (w, h) = (TILE * count as usize, 2 * TILE);
        let mut img = vec![[255u8; 3]; w * h];
        for i in 0..count {
            let t = Instant::now();
            let c = match generate_instance(class, i, opts.seed, &opts) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{e}");
                    continue;
                }
            };
            let m = &c.mesh;
            println!(
                "{class:<9} #{i:02}: attempts {} raw {:>6} -> V {:>5} E {:>5} F {:>5} genus {} ({:.2} s)",
                c.attempts,
                c.raw_faces,
                m.num_vertices(),
                m.num_edges(),
                m.num_faces(),
                m.genus(),
                t.elapsed().as_secs_f64()
            );
            // Two views: along -z and along -y.
            for view in 0..2 {
                let mut zbuf = vec![f64::NEG_INFINITY; TILE * TILE];
                for (k, f) in m.faces().enumerate() {
                    let p: Vec<glam::DVec3> = m
                        .face_vertices(f)
                        .map(|v| {
                            let q = m.position(v);
                            if view == 0 {
                                q
                            } else {
                                glam::DVec3::new(q.x, -q.z, q.y)
                            }
                        })
                        .collect();
                    let n = (p[2] - p[0]).cross(p[3] - p[1]).normalize_or_zero();
                    let shade =
                        0.25 + 0.75 * n.dot(glam::DVec3::new(0.3, 0.4, 0.87).normalize()).abs();
                    let col = colour(c.face_parts[k]);
                    let px = |q: glam::DVec3| {
                        (
                            (q.x * 0.48 + 0.5) * TILE as f64,
                            (0.5 - q.y * 0.48) * TILE as f64,
                            q.z,
                        )
                    };
                    for tri in [[0, 1, 2], [0, 2, 3]] {
                        let [a, b, cc] = tri.map(|j| px(p[j]));
                        let (x0, x1) = (
                            a.0.min(b.0).min(cc.0).floor().max(0.0) as usize,
                            a.0.max(b.0).max(cc.0).ceil().min(TILE as f64 - 1.0) as usize,
                        );
                        let (y0, y1) = (
                            a.1.min(b.1).min(cc.1).floor().max(0.0) as usize,
                            a.1.max(b.1).max(cc.1).ceil().min(TILE as f64 - 1.0) as usize,
                        );
                        let area = (b.0 - a.0) * (cc.1 - a.1) - (b.1 - a.1) * (cc.0 - a.0);
                        if area.abs() < 1e-12 {
                            continue;
                        }
                        for y in y0..=y1 {
                            for x in x0..=x1 {
                                let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
                                let w0 =
                                    ((b.0 - fx) * (cc.1 - fy) - (b.1 - fy) * (cc.0 - fx)) / area;
                                let w1 =
                                    ((cc.0 - fx) * (a.1 - fy) - (cc.1 - fy) * (a.0 - fx)) / area;
                                let w2 = 1.0 - w0 - w1;
                                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                                    continue;
                                }
                                let z = w0 * a.2 + w1 * b.2 + w2 * cc.2;
                                if z > zbuf[y * TILE + x] {
                                    zbuf[y * TILE + x] = z;
                                    let edge =
                                        w0.min(w1).min(w2) < 0.04 && tri == [0, 1, 2] && w1 < 0.04;
                                    let s = if edge { 0.6 * shade } else { shade };
                                    img[(y + view * TILE) * w + x + i as usize * TILE] =
                                        col.map(|ch| (ch * s * 255.0) as u8);
                                }
                            }
                        }
                    }
                }
            }
        }
        let path = out.join(format!("{}.png", class.name()));
        if let Err(e) = std::fs::write(&path, png(w, h, &img)) {
            eprintln!("{}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}

/// A minimal PNG encoder (RGB, stored deflate blocks).
fn png(w: usize, h: usize, px: &[[u8; 3]]) -> Vec<u8> {
    let mut raw = Vec::with_capacity(h * (3 * w + 1));
    for y in 0..h {
        raw.push(0);
        for x in 0..w {
            raw.extend_from_slice(&px[y * w + x]);
        }
    }
    let mut z = vec![0x78, 0x01];
    let chunks: Vec<&[u8]> = raw.chunks(65535).collect();
    for (i, c) in chunks.iter().enumerate() {
        z.push(u8::from(i + 1 == chunks.len()));
        z.extend_from_slice(&(c.len() as u16).to_le_bytes());
        z.extend_from_slice(&(!(c.len() as u16)).to_le_bytes());
        z.extend_from_slice(c);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &byte in &raw {
        a = (a + byte as u32) % 65521;
        b = (b + a) % 65521;
    }
    z.extend_from_slice(&((b << 16) | a).to_be_bytes());
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&(w as u32).to_be_bytes());
    ihdr.extend_from_slice(&(h as u32).to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    for (kind, data) in [(b"IHDR", ihdr), (b"IDAT", z), (b"IEND", Vec::new())] {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut crc_in = kind.to_vec();
        crc_in.extend_from_slice(&data);
        out.extend_from_slice(&crc_in);
        out.extend_from_slice(&crc32(&crc_in).to_be_bytes());
    }
    out
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

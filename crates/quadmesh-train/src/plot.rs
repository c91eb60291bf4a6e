//! Minimal PNG output: an encoder (zlib via flate2, CRC-32 table), a line-plot rasteriser
//! and the colours of segmentation labels (meshes are drawn by [`crate::render`]).

use std::io::Write;

use flate2::Compression;
use flate2::write::ZlibEncoder;

/// An RGB image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major RGB bytes, `3 * width * height`.
    pub rgb: Vec<u8>,
}

impl Image {
    /// A `width x height` image filled with `color`.
    #[must_use]
    pub fn new(width: usize, height: usize, color: [u8; 3]) -> Self {
        Self {
            width,
            height,
            rgb: color.repeat(width * height),
        }
    }

    /// Sets a pixel (ignored outside the image).
    pub fn set(&mut self, x: i64, y: i64, color: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = 3 * (y as usize * self.width + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&color);
        }
    }

    /// A line from `(x0, y0)` to `(x1, y1)` (Bresenham), `thick` pixels wide.
    pub fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), color: [u8; 3], thick: i64) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            for ox in 0..thick {
                for oy in 0..thick {
                    self.set(x + ox - thick / 2, y + oy - thick / 2, color);
                }
            }
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// The PNG encoding (8-bit RGB, no interlace).
    #[must_use]
    pub fn to_png(&self) -> Vec<u8> {
        let mut raw = Vec::with_capacity((3 * self.width + 1) * self.height);
        for row in self.rgb.chunks_exact(3 * self.width.max(1)) {
            raw.push(0); // filter: none
            raw.extend_from_slice(row);
        }
        let mut z = ZlibEncoder::new(Vec::new(), Compression::default());
        // Writing into a Vec cannot fail.
        let _ = z.write_all(&raw);
        let idat = z.finish().unwrap_or_default();
        let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(&(self.width as u32).to_be_bytes());
        ihdr.extend_from_slice(&(self.height as u32).to_be_bytes());
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
        chunk(&mut out, b"IHDR", &ihdr);
        chunk(&mut out, b"IDAT", &idat);
        chunk(&mut out, b"IEND", &[]);
        out
    }
}

fn crc_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    for (n, slot) in t.iter_mut().enumerate() {
        let mut c = n as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
        *slot = c;
    }
    t
}

/// CRC-32 (ISO-HDLC, as PNG uses it).
#[must_use]
pub fn crc32(parts: &[&[u8]]) -> u32 {
    let t = crc_table();
    let mut c = 0xFFFF_FFFFu32;
    for part in parts {
        for &b in *part {
            c = t[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
        }
    }
    c ^ 0xFFFF_FFFF
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    out.extend_from_slice(&crc32(&[kind, data]).to_be_bytes());
}

/// One series of a line plot.
#[derive(Clone, Debug)]
pub struct Series<'a> {
    /// `(x, y)` points in order.
    pub points: &'a [(f64, f64)],
    /// Line colour.
    pub color: [u8; 3],
}

/// The colours of segmentation labels (`label % 10`): red, blue, green, purple, orange,
/// brown, pink, grey, yellow, black (ColorBrewer's Set1).
pub const LABEL_COLORS: [[u8; 3]; 10] = [
    [228, 26, 28],
    [55, 126, 184],
    [77, 175, 74],
    [152, 78, 163],
    [255, 127, 0],
    [166, 86, 40],
    [247, 129, 191],
    [153, 153, 153],
    [255, 255, 51],
    [0, 0, 0],
];

/// The colour of segmentation label `label` ([`LABEL_COLORS`]), in pictures and in the face
/// colours of `quadmesh predict`'s PLY files.
#[must_use]
pub fn label_colour(label: u32) -> [u8; 3] {
    LABEL_COLORS[label as usize % LABEL_COLORS.len()]
}

/// Plot colours: blue, orange, green, red.
pub const COLORS: [[u8; 3]; 4] = [[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40]];

/// A line plot of `series` with a frame and light grid lines at 10 % steps of each axis;
/// `y_range` fixes the y axis (else the data's range). No text: the caller documents axes.
#[must_use]
pub fn line_plot(
    series: &[Series<'_>],
    width: usize,
    height: usize,
    y_range: Option<(f64, f64)>,
) -> Image {
    let mut img = Image::new(width, height, [255, 255, 255]);
    let (l, r, t, b) = (40i64, width as i64 - 20, 20i64, height as i64 - 30);
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if let Some((a, bb)) = y_range {
        y0 = a;
        y1 = bb;
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-12 {
        y1 = y0 + 1.0;
    }
    let px = |x: f64| l + ((x - x0) / (x1 - x0) * (r - l) as f64).round() as i64;
    let py = |y: f64| b - ((y - y0) / (y1 - y0) * (b - t) as f64).round() as i64;
    let grid = [225, 225, 225];
    for k in 1..10 {
        let gx = l + (r - l) * k / 10;
        let gy = t + (b - t) * k / 10;
        img.line((gx, t), (gx, b), grid, 1);
        img.line((l, gy), (r, gy), grid, 1);
    }
    let black = [0, 0, 0];
    img.line((l, t), (r, t), black, 1);
    img.line((l, b), (r, b), black, 1);
    img.line((l, t), (l, b), black, 1);
    img.line((r, t), (r, b), black, 1);
    for s in series {
        let mut prev: Option<(i64, i64)> = None;
        for &(x, y) in s.points {
            if !(x.is_finite() && y.is_finite()) {
                prev = None;
                continue;
            }
            let p = (px(x), py(y.clamp(y0, y1)));
            match prev {
                Some(q) => img.line(q, p, s.color, 2),
                None => img.line(p, p, s.color, 3),
            }
            prev = Some(p);
        }
    }
    img
}

//! Pictures of segmented meshes, drawn in-process by a small software rasteriser: an
//! orthographic view from one fixed direction ([`view_frame`]), a z-buffer, and flat
//! shading of each face by its label's colour ([`crate::plot::label_colour`]) times
//! `0.3 + 0.7 |n . v|` (`n` the face's unit normal, `v` the unit vector towards the viewer;
//! faces are two-sided). Each face is filled as a fan of triangles from its first corner.
//!
//! [`segmentation_sheet`] puts meshes side by side: one row per mesh, the predicted labels
//! on the left and the true labels on the right, each in a [`TILE`] x [`TILE`] tile on
//! white with a light grey frame. Training writes one for a few test meshes after the last
//! epoch of a segmentation run (`plots/segmentation.png`).

use glam::DVec3;
use quadmesh_core::Mesh;

use crate::metrics::face_vector_area;
use crate::plot::{Image, label_colour};

/// Side of one tile of [`segmentation_sheet`], in pixels.
pub const TILE: usize = 256;

/// The background of a picture.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];

/// The frame around each tile of a sheet.
pub const FRAME: [u8; 3] = [210, 210, 210];

/// Share of a tile's side left empty on each side of the mesh.
const MARGIN: f64 = 0.06;

/// The view: `(right, up, towards the viewer)`, orthonormal. The mesh is seen from the
/// direction `(1, 1, 1)` with the `y` axis pointing up on the screen.
#[must_use]
pub fn view_frame() -> (DVec3, DVec3, DVec3) {
    let toward = DVec3::ONE.normalize();
    let right = DVec3::Y.cross(toward).normalize();
    let up = toward.cross(right);
    (right, up, toward)
}

/// A `size` x `size` picture of `mesh` (compact, faces `0..F`) with face `k` in the colour
/// of `face_labels[k]` (label 0 where the list is short), the mesh's projection centred
/// and scaled to fill the picture but for a margin.
#[must_use]
pub fn render_faces(mesh: &Mesh, face_labels: &[u32], size: usize) -> Image {
    let mut img = Image::new(size, size, BACKGROUND);
    let (right, up, toward) = view_frame();
    let projected: Vec<DVec3> = mesh
        .positions()
        .iter()
        .map(|&p| DVec3::new(p.dot(right), p.dot(up), p.dot(toward)))
        .collect();
    let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
    for v in mesh.vertices() {
        let p = projected[v.index()];
        if p.is_finite() {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if lo.x > hi.x {
        return img;
    }
    let extent = (hi.x - lo.x).max(hi.y - lo.y);
    let scale = if extent > 0.0 {
        size as f64 * (1.0 - 2.0 * MARGIN) / extent
    } else {
        1.0
    };
    let centre = 0.5 * (lo + hi);
    let half = 0.5 * size as f64;
    let screen = |p: DVec3| {
        DVec3::new(
            half + (p.x - centre.x) * scale,
            half - (p.y - centre.y) * scale,
            p.z,
        )
    };
    let mut depth = vec![f64::NEG_INFINITY; size * size];
    let mut corners = Vec::with_capacity(4);
    for (k, f) in mesh.faces().enumerate() {
        let n = face_vector_area(mesh, f);
        let facing = if n.length() > 0.0 {
            n.normalize().dot(toward).abs()
        } else {
            0.0
        };
        let shade = 0.3 + 0.7 * facing;
        let colour =
            label_colour(face_labels.get(k).copied().unwrap_or(0)).map(|c| shaded(c, shade));
        corners.clear();
        corners.extend(mesh.face_vertices(f).map(|v| screen(projected[v.index()])));
        for i in 1..corners.len().saturating_sub(1) {
            let tri = [corners[0], corners[i], corners[i + 1]];
            fill_triangle(&mut img, &mut depth, tri, colour);
        }
    }
    img
}

/// `c` times `shade` (0..=1), rounded.
fn shaded(c: u8, shade: f64) -> u8 {
    (f64::from(c) * shade).round().clamp(0.0, 255.0) as u8
}

/// Fills the pixels whose centres lie in the screen triangle `tri` (either orientation)
/// and are nearer the viewer than what `depth` holds there.
fn fill_triangle(img: &mut Image, depth: &mut [f64], tri: [DVec3; 3], colour: [u8; 3]) {
    let [a, b, c] = tri;
    let edge =
        |p: DVec3, q: DVec3, x: f64, y: f64| (q.x - p.x) * (y - p.y) - (q.y - p.y) * (x - p.x);
    let area = edge(a, b, c.x, c.y);
    if !area.is_finite() || area == 0.0 {
        return;
    }
    let (w, h) = (img.width as f64, img.height as f64);
    let x0 = a.x.min(b.x).min(c.x).floor().max(0.0) as usize;
    let y0 = a.y.min(b.y).min(c.y).floor().max(0.0) as usize;
    let x1 = a.x.max(b.x).max(c.x).ceil().min(w) as usize;
    let y1 = a.y.max(b.y).max(c.y).ceil().min(h) as usize;
    for y in y0..y1 {
        for x in x0..x1 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let (wa, wb, wc) = (
                edge(b, c, px, py) / area,
                edge(c, a, px, py) / area,
                edge(a, b, px, py) / area,
            );
            if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                continue;
            }
            let z = wa * a.z + wb * b.z + wc * c.z;
            let i = y * img.width + x;
            if z > depth[i] {
                depth[i] = z;
                img.rgb[3 * i..3 * i + 3].copy_from_slice(&colour);
            }
        }
    }
}

/// One mesh of a [`segmentation_sheet`]: the mesh, its predicted and its true face labels.
#[derive(Clone, Copy, Debug)]
pub struct SheetRow<'a> {
    /// The mesh (compact).
    pub mesh: &'a Mesh,
    /// Predicted label per face.
    pub predicted: &'a [u32],
    /// True label per face.
    pub truth: &'a [u32],
}

/// A picture of `rows`, `2 TILE` wide and `rows.len() TILE` high: row `i` shows mesh `i`
/// coloured by its predicted labels (left) and by its true labels (right).
#[must_use]
pub fn segmentation_sheet(rows: &[SheetRow<'_>]) -> Image {
    let mut sheet = Image::new(2 * TILE, rows.len() * TILE, BACKGROUND);
    for (r, row) in rows.iter().enumerate() {
        for (c, labels) in [row.predicted, row.truth].into_iter().enumerate() {
            let tile = render_faces(row.mesh, labels, TILE);
            let (ox, oy) = (c * TILE, r * TILE);
            for y in 0..TILE {
                let dst = 3 * ((oy + y) * sheet.width + ox);
                sheet.rgb[dst..dst + 3 * TILE]
                    .copy_from_slice(&tile.rgb[3 * y * TILE..3 * (y + 1) * TILE]);
            }
            let (x0, y0) = (ox as i64, oy as i64);
            let (x1, y1) = (x0 + TILE as i64 - 1, y0 + TILE as i64 - 1);
            sheet.line((x0, y0), (x1, y0), FRAME, 1);
            sheet.line((x0, y1), (x1, y1), FRAME, 1);
            sheet.line((x0, y0), (x0, y1), FRAME, 1);
            sheet.line((x1, y0), (x1, y1), FRAME, 1);
        }
    }
    sheet
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A unit square facing the viewer, labelled 1: the centre pixel is label 1's colour at
    /// full shade, the corners are background, and a second square behind it is hidden.
    #[test]
    fn a_square_facing_the_viewer_is_drawn_in_its_label_colour() {
        let (right, up, toward) = view_frame();
        assert!((right.dot(up)).abs() < 1e-12 && (up.dot(toward)).abs() < 1e-12);
        let square = |depth: f64| -> Vec<DVec3> {
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .iter()
                .map(|&(x, y)| x * right + y * up + depth * toward)
                .collect()
        };
        let mut positions = square(0.0);
        positions.extend(square(-1.0));
        let mesh = Mesh::from_quads(&positions, &[[0, 1, 2, 3], [4, 5, 6, 7]]).expect("squares");
        let img = render_faces(&mesh, &[1, 2], 64);
        let px = |x: usize, y: usize| img.rgb[3 * (y * 64 + x)..3 * (y * 64 + x) + 3].to_vec();
        assert_eq!(px(32, 32), label_colour(1));
        assert_eq!(px(0, 0), BACKGROUND);
        assert!(img.rgb.chunks(3).all(|p| p != label_colour(2)), "hidden");
    }
}

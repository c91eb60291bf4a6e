//! Surface nets: a pure-quad mesh straight from a sampled implicit field.
//!
//! The field is sampled on a regular grid. Every cell whose eight corners do
//! not all have the same sign gets one vertex (the mean of the zero crossings
//! on its edges); every grid edge whose two ends differ in sign gets one quad,
//! joining the four cells around it and wound so that its normal points from
//! the inside (negative) to the outside. Points with value exactly zero count
//! as outside.
//!
//! The result is closed when the grid's outer layer is outside the solid, but
//! not always manifold: a grid face whose four corners alternate in sign puts
//! four quads on one edge, and a cell crossed by two sheets gives a vertex two
//! fans. [`Mesh::from_quads`] detects both; the generator then re-samples with
//! a shifted grid (see `generate`).

use glam::DVec3;
use quadmesh_core::{Mesh, MeshError};
use rayon::prelude::*;

use crate::field::Field;

const NONE: u32 = u32::MAX;

/// A regular grid of sample points.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Position of sample point `(0, 0, 0)`.
    pub origin: DVec3,
    /// Spacing between neighbouring samples.
    pub step: f64,
    /// Number of sample points along x, y and z (each at least 2).
    pub dims: [usize; 3],
}

impl Grid {
    /// A grid covering the box `lo..hi` with spacing `step`, plus `pad` extra
    /// layers of samples on every side, shifted by `shift` (in units of
    /// `step`, each component in `0..1`).
    pub fn covering(lo: DVec3, hi: DVec3, step: f64, pad: usize, shift: DVec3) -> Grid {
        let ext = (hi - lo) / step;
        let dims = [ext.x, ext.y, ext.z].map(|e| e.ceil().max(1.0) as usize + 1 + 2 * pad);
        Grid {
            origin: lo - DVec3::splat(pad as f64 * step) - shift * step,
            step,
            dims,
        }
    }
    /// Number of sample points.
    pub fn num_points(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }
    /// Position of sample point `(i, j, k)`.
    pub fn point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + DVec3::new(i as f64, j as f64, k as f64) * self.step
    }
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }
    fn cell_index(&self, i: usize, j: usize, k: usize) -> usize {
        i + (self.dims[0] - 1) * (j + (self.dims[1] - 1) * k)
    }
}

/// Field values at every grid point (x fastest, then y, then z).
///
/// Each value is computed independently, so the parallel evaluation gives
/// the same numbers as a serial one.
pub fn sample(field: &Field, grid: &Grid) -> Vec<f64> {
    let [nx, ny, nz] = grid.dims;
    let mut values = vec![0.0; grid.num_points()];
    values
        .par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, slab)| {
            for j in 0..ny {
                for i in 0..nx {
                    slab[i + nx * j] = field.value(grid.point(i, j, k));
                }
            }
        });
    debug_assert_eq!(values.len(), nx * ny * nz);
    values
}

/// A quad soup extracted by [`extract`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QuadSoup {
    /// Vertex positions (one per sign-changing cell that a kept quad uses).
    pub positions: Vec<DVec3>,
    /// For each vertex, the grid cell `(i, j, k)` it lies in.
    pub cells: Vec<[u32; 3]>,
    /// Quads (0-based vertex indices), normals pointing outwards.
    pub quads: Vec<[u32; 4]>,
}

/// Why extraction produced nothing usable.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ExtractError {
    /// A sample on the grid's outer layer is inside the solid, so the surface
    /// would be cut open.
    #[error("grid sample ({i}, {j}, {k}) on the outer layer is inside the solid")]
    TouchesBoundary {
        /// x index.
        i: usize,
        /// y index.
        j: usize,
        /// z index.
        k: usize,
    },
    /// No sample is inside the solid.
    #[error("no grid sample is inside the solid")]
    Empty,
    /// The grid has fewer than 2 samples along an axis, or the value count
    /// does not match it.
    #[error("grid of {dims:?} samples does not fit {values} values")]
    BadGrid {
        /// The grid's sample counts.
        dims: [usize; 3],
        /// Values given.
        values: usize,
    },
}

/// Surface nets on sampled `values` (see the module docs). Only the largest
/// connected component (most quads; the one met first on ties) is kept.
pub fn extract(grid: &Grid, values: &[f64]) -> Result<QuadSoup, ExtractError> {
    let [nx, ny, nz] = grid.dims;
    if grid.dims.iter().any(|&n| n < 2) || values.len() != grid.num_points() {
        return Err(ExtractError::BadGrid {
            dims: grid.dims,
            values: values.len(),
        });
    }
    let inside = |i: usize, j: usize, k: usize| values[grid.index(i, j, k)] < 0.0;
    // The outer layer must be outside.
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let on_border =
                    i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
                if on_border && inside(i, j, k) {
                    return Err(ExtractError::TouchesBoundary { i, j, k });
                }
            }
        }
    }
    // One vertex per surface patch of every mixed cell.
    let (cx, cy, cz) = (nx - 1, ny - 1, nz - 1);
    let mut cell_record = vec![NONE; cx * cy * cz];
    let mut records: Vec<CellPatches> = Vec::new();
    let mut positions = Vec::new();
    let mut cells = Vec::new();
    for k in 0..cz {
        for j in 0..cy {
            for i in 0..cx {
                let value = |o: [usize; 3]| values[grid.index(i + o[0], j + o[1], k + o[2])];
                let mut mask = 0u8;
                for c in 0..8 {
                    if value(corner(c)) < 0.0 {
                        mask |= 1 << c;
                    }
                }
                if mask == 0 || mask == 0xff {
                    continue;
                }
                let patch_of_edge = cell_patches(&value);
                let patches = patch_of_edge
                    .iter()
                    .filter(|&&p| p != NO_PATCH)
                    .max()
                    .map_or(0, |&m| m as usize + 1);
                let base = positions.len() as u32;
                let mut sum = [DVec3::ZERO; 4];
                let mut n = [0.0f64; 4];
                for (e, &p) in patch_of_edge.iter().enumerate() {
                    if p == NO_PATCH {
                        continue;
                    }
                    let [ca, cb] = edge_corners(e);
                    let (va, vb) = (value(ca), value(cb));
                    let t = va / (va - vb);
                    let pa = DVec3::new(ca[0] as f64, ca[1] as f64, ca[2] as f64);
                    let pb = DVec3::new(cb[0] as f64, cb[1] as f64, cb[2] as f64);
                    sum[p as usize] += pa + (pb - pa) * t;
                    n[p as usize] += 1.0;
                }
                for p in 0..patches {
                    positions.push(grid.point(i, j, k) + sum[p] / n[p] * grid.step);
                    cells.push([i as u32, j as u32, k as u32]);
                }
                cell_record[grid.cell_index(i, j, k)] = records.len() as u32;
                records.push(CellPatches {
                    base,
                    patch_of_edge,
                });
            }
        }
    }
    if positions.is_empty() {
        return Err(ExtractError::Empty);
    }
    // One quad per sign-changing grid edge, joining the patch vertices of
    // the four cells around it that contain this edge. For an edge along
    // axis `a`, the other two axes (u, v) are such that u x v = a, and the
    // four cells in order (u-1, v-1), (u, v-1), (u, v), (u-1, v) turn
    // counter-clockwise about +a.
    let mut quads = Vec::new();
    let vertex = |c: [usize; 3], local: usize| {
        let r = &records[cell_record[grid.cell_index(c[0], c[1], c[2])] as usize];
        r.base + r.patch_of_edge[local] as u32
    };
    // Edges off the outer layer only: the other two coordinates of an edge
    // on it are on the border, where both ends are outside.
    let interior = |x: usize, n: usize| x >= 1 && x + 1 < n;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let here = inside(i, j, k);
                // x edge to (i+1, j, k): u = y, v = z; local index dy + 2 dz.
                if i + 1 < nx && interior(j, ny) && interior(k, nz) && here != inside(i + 1, j, k) {
                    let q = [
                        vertex([i, j - 1, k - 1], 3),
                        vertex([i, j, k - 1], 2),
                        vertex([i, j, k], 0),
                        vertex([i, j - 1, k], 1),
                    ];
                    quads.push(orient(q, here));
                }
                // y edge to (i, j+1, k): u = z, v = x; local index 4 + dx + 2 dz.
                if j + 1 < ny && interior(i, nx) && interior(k, nz) && here != inside(i, j + 1, k) {
                    let q = [
                        vertex([i - 1, j, k - 1], 4 + 3),
                        vertex([i - 1, j, k], 4 + 1),
                        vertex([i, j, k], 4),
                        vertex([i, j, k - 1], 4 + 2),
                    ];
                    quads.push(orient(q, here));
                }
                // z edge to (i, j, k+1): u = x, v = y; local index 8 + dx + 2 dy.
                if k + 1 < nz && interior(i, nx) && interior(j, ny) && here != inside(i, j, k + 1) {
                    let q = [
                        vertex([i - 1, j - 1, k], 8 + 3),
                        vertex([i, j - 1, k], 8 + 2),
                        vertex([i, j, k], 8),
                        vertex([i - 1, j, k], 8 + 1),
                    ];
                    quads.push(orient(q, here));
                }
            }
        }
    }
    debug_assert!(quads.iter().all(|q| q.iter().all(|&v| v != NONE)));
    Ok(largest_component(QuadSoup {
        positions,
        cells,
        quads,
    }))
}

const NO_PATCH: u8 = u8::MAX;

/// The patches of one mixed cell: vertex `base + patch_of_edge[e]` belongs
/// to the patch crossing local edge `e` (`NO_PATCH` where `e` has no
/// crossing).
struct CellPatches {
    base: u32,
    patch_of_edge: [u8; 12],
}

/// Offset of cell corner `c` (bit 0: x, bit 1: y, bit 2: z).
fn corner(c: usize) -> [usize; 3] {
    [c & 1, (c >> 1) & 1, (c >> 2) & 1]
}

/// The other two axes of `a`, in increasing order.
fn others(a: usize) -> (usize, usize) {
    match a {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// Local index of the cell edge along `axis` starting at corner offset `o`
/// (`o[axis] == 0`): `4 axis + o[b] + 2 o[c]` with `(b, c)` the other axes.
fn edge_index(axis: usize, o: [usize; 3]) -> usize {
    let (b, c) = others(axis);
    4 * axis + o[b] + 2 * o[c]
}

/// The two corner offsets of local edge `e`.
fn edge_corners(e: usize) -> [[usize; 3]; 2] {
    let axis = e / 4;
    let (b, c) = others(axis);
    let mut o = [0; 3];
    o[b] = e & 1;
    o[c] = (e >> 1) & 1;
    let mut o2 = o;
    o2[axis] = 1;
    [o, o2]
}

/// Group the crossing edges of a cell into surface patches, as marching
/// cubes would: on each cell face, crossings are joined in pairs; a face
/// with four crossings (corners alternating in sign) joins them around its
/// outside corners when the mean of its corner values is negative (the
/// inside corners connect through the face centre), around its inside
/// corners otherwise. The mean is summed in a fixed global corner order, so
/// both cells sharing a face decide alike. Patches are numbered in order of
/// their lowest edge.
fn cell_patches(value: &impl Fn([usize; 3]) -> f64) -> [u8; 12] {
    let inside = |o: [usize; 3]| value(o) < 0.0;
    let crosses = |e: usize| {
        let [a, b] = edge_corners(e);
        inside(a) != inside(b)
    };
    let mut parent: [u8; 12] = std::array::from_fn(|e| e as u8);
    fn root(parent: &mut [u8; 12], mut x: u8) -> u8 {
        while parent[x as usize] != x {
            x = parent[x as usize];
        }
        x
    }
    let join = |parent: &mut [u8; 12], a: usize, b: usize| {
        let (ra, rb) = (root(parent, a as u8), root(parent, b as u8));
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        parent[hi as usize] = lo;
    };
    for axis in 0..3 {
        let (u, v) = others(axis);
        for s in 0..2 {
            // Face corners c(ou, ov) and their two face edges.
            let at = |ou: usize, ov: usize| {
                let mut o = [0; 3];
                o[axis] = s;
                o[u] = ou;
                o[v] = ov;
                o
            };
            // e_u(ov): along u at v-offset ov; e_v(ou): along v at u-offset ou.
            let e_u = |ov: usize| edge_index(u, at(0, ov));
            let e_v = |ou: usize| edge_index(v, at(ou, 0));
            let face_edges = [e_u(0), e_u(1), e_v(0), e_v(1)];
            let crossing: Vec<usize> = face_edges.into_iter().filter(|&e| crosses(e)).collect();
            match crossing.len() {
                2 => join(&mut parent, crossing[0], crossing[1]),
                4 => {
                    let mean =
                        value(at(0, 0)) + value(at(1, 0)) + value(at(0, 1)) + value(at(1, 1));
                    let pair_inside = mean >= 0.0;
                    for (ou, ov) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        if inside(at(ou, ov)) == pair_inside {
                            join(&mut parent, e_u(ov), e_v(ou));
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let mut patch = [NO_PATCH; 12];
    let mut next = 0u8;
    let mut id_of_root = [NO_PATCH; 12];
    for (e, slot) in patch.iter_mut().enumerate() {
        if !crosses(e) {
            continue;
        }
        let r = root(&mut parent, e as u8) as usize;
        if id_of_root[r] == NO_PATCH {
            id_of_root[r] = next;
            next += 1;
        }
        *slot = id_of_root[r];
    }
    patch
}

/// Counter-clockwise about the axis when the edge leaves the solid (`inside`
/// at its start), reversed otherwise.
fn orient(q: [u32; 4], inside_at_start: bool) -> [u32; 4] {
    if inside_at_start {
        q
    } else {
        [q[0], q[3], q[2], q[1]]
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[parent[x as usize] as usize];
        parent[x as usize] = p;
        x = p;
    }
    x
}

/// Keep the quads of the component (by shared vertices) with the most quads,
/// the component of the earliest quad on ties, and renumber its vertices in
/// their original order.
pub fn largest_component(soup: QuadSoup) -> QuadSoup {
    let nv = soup.positions.len();
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    for q in &soup.quads {
        for w in 1..4 {
            let (a, b) = (find(&mut parent, q[0]), find(&mut parent, q[w]));
            if a != b {
                let (lo, hi) = (a.min(b), a.max(b));
                parent[hi as usize] = lo;
            }
        }
    }
    let mut count = vec![0usize; nv];
    let mut first = vec![usize::MAX; nv];
    for (n, q) in soup.quads.iter().enumerate() {
        let r = find(&mut parent, q[0]) as usize;
        count[r] += 1;
        first[r] = first[r].min(n);
    }
    let Some(best) = (0..nv)
        .filter(|&r| count[r] > 0)
        .max_by(|&a, &b| count[a].cmp(&count[b]).then(first[b].cmp(&first[a])))
    else {
        return soup;
    };
    let keep: Vec<bool> = soup
        .quads
        .iter()
        .map(|q| find(&mut parent, q[0]) as usize == best)
        .collect();
    let mut used = vec![false; nv];
    for (q, _) in soup.quads.iter().zip(&keep).filter(|(_, k)| **k) {
        for &v in q {
            used[v as usize] = true;
        }
    }
    let mut remap = vec![NONE; nv];
    let mut out = QuadSoup::default();
    for v in 0..nv {
        if used[v] {
            remap[v] = out.positions.len() as u32;
            out.positions.push(soup.positions[v]);
            out.cells.push(soup.cells[v]);
        }
    }
    out.quads = soup
        .quads
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(q, _)| q.map(|v| remap[v as usize]))
        .collect();
    out
}

/// Move every vertex towards the zero set with `steps` Newton steps along
/// the field gradient, keeping it inside its grid cell.
pub fn relax(soup: &mut QuadSoup, field: &Field, grid: &Grid, steps: usize) {
    let h = grid.step;
    let eps = 1e-3 * h;
    soup.positions
        .par_iter_mut()
        .zip(soup.cells.par_iter())
        .for_each(|(p, c)| {
            let lo = grid.point(c[0] as usize, c[1] as usize, c[2] as usize);
            let hi = lo + DVec3::splat(h);
            for _ in 0..steps {
                let f = field.value(*p);
                let g = field.gradient(*p, eps);
                let g2 = g.length_squared();
                if g2 < 1e-12 || !f.is_finite() {
                    break;
                }
                let mut delta = g * (f / g2);
                let len = delta.length();
                if len > 0.5 * h {
                    delta *= 0.5 * h / len;
                }
                *p = (*p - delta).clamp(lo, hi);
            }
        });
}

/// Build the half-edge mesh of a soup (fails on non-manifold input).
pub fn to_mesh(soup: &QuadSoup) -> Result<Mesh, MeshError> {
    Mesh::from_quads(&soup.positions, &soup.quads)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Shape;
    use crate::parts::Part;

    fn sphere_field(r: f64) -> Field {
        let mut f = Field::default();
        f.push(
            Shape::Ellipsoid {
                center: DVec3::ZERO,
                frame: glam::DMat3::IDENTITY,
                radii: DVec3::splat(r),
            },
            Part::Body,
            0.0,
        );
        f
    }

    fn signed_volume(m: &Mesh) -> f64 {
        let mut vol = 0.0;
        for f in m.faces() {
            let c: Vec<DVec3> = m.face_vertices(f).map(|v| m.position(v)).collect();
            for t in 1..c.len() - 1 {
                vol += c[0].dot(c[t].cross(c[t + 1])) / 6.0;
            }
        }
        vol
    }

    #[test]
    fn sphere_is_a_closed_outward_genus_zero_quad_mesh() {
        let field = sphere_field(1.0);
        for shift in [DVec3::ZERO, DVec3::new(0.3, 0.7, 0.1)] {
            let grid = Grid::covering(DVec3::splat(-1.0), DVec3::splat(1.0), 0.1, 2, shift);
            let values = sample(&field, &grid);
            let mut soup = extract(&grid, &values).expect("sphere extracts");
            relax(&mut soup, &field, &grid, 3);
            let mesh = to_mesh(&soup).expect("sphere is manifold");
            mesh.check_invariants().expect("invariants");
            assert_eq!(mesh.num_boundary_edges(), 0);
            assert_eq!(mesh.num_components(), 1);
            assert_eq!(mesh.genus(), 0);
            let vol = signed_volume(&mesh);
            let want = 4.0 / 3.0 * std::f64::consts::PI;
            assert!((vol - want).abs() < 0.05 * want, "volume {vol} vs {want}");
            for v in mesh.vertices() {
                assert!((mesh.position(v).length() - 1.0).abs() < 1e-3);
            }
        }
    }

    #[test]
    fn keeps_the_largest_of_two_blobs() {
        let mut field = sphere_field(1.0);
        field.push(
            Shape::Ellipsoid {
                center: DVec3::X * 3.0,
                frame: glam::DMat3::IDENTITY,
                radii: DVec3::splat(0.5),
            },
            Part::Head,
            0.0,
        );
        let grid = Grid::covering(
            DVec3::splat(-1.0),
            DVec3::new(3.5, 1.0, 1.0),
            0.1,
            2,
            DVec3::ZERO,
        );
        let soup = extract(&grid, &sample(&field, &grid)).expect("extracts");
        let mesh = to_mesh(&soup).expect("manifold");
        assert_eq!(mesh.num_components(), 1);
        assert!(soup.positions.iter().all(|p| p.x < 1.5));
    }

    #[test]
    fn refuses_a_solid_cut_by_the_grid() {
        let field = sphere_field(1.0);
        let grid = Grid::covering(DVec3::splat(-0.5), DVec3::splat(0.5), 0.1, 0, DVec3::ZERO);
        assert!(matches!(
            extract(&grid, &sample(&field, &grid)),
            Err(ExtractError::TouchesBoundary { .. })
        ));
        let empty = sphere_field(0.01);
        let grid = Grid::covering(
            DVec3::splat(0.5),
            DVec3::splat(1.0),
            0.1,
            1,
            DVec3::splat(0.5),
        );
        assert_eq!(
            extract(&grid, &sample(&empty, &grid)),
            Err(ExtractError::Empty)
        );
        let flat = Grid {
            dims: [5, 1, 5],
            ..grid
        };
        assert!(matches!(
            extract(&flat, &[1.0; 25]),
            Err(ExtractError::BadGrid { .. })
        ));
    }

    /// Two inside samples at opposite corners of one grid face: the face is
    /// ambiguous, and plain surface nets puts four quads on one edge.
    fn diagonal_pair(inside: f64) -> Result<Mesh, MeshError> {
        let grid = Grid {
            origin: DVec3::ZERO,
            step: 1.0,
            dims: [4, 4, 3],
        };
        let mut values = vec![1.0; grid.num_points()];
        values[grid.index(1, 1, 1)] = inside;
        values[grid.index(2, 2, 1)] = inside;
        to_mesh(&extract(&grid, &values).expect("extracts"))
    }

    /// Decided "separate" (face centre outside), the patch split gives two
    /// closed octahedra; one is kept.
    #[test]
    fn ambiguous_face_decided_apart_is_manifold() {
        let mesh = diagonal_pair(-1.0).expect("manifold");
        mesh.check_invariants().expect("invariants");
        assert_eq!(mesh.num_boundary_edges(), 0);
        assert_eq!(mesh.num_faces(), 6);
    }

    /// Decided "joined" with a single sample layer, the cells below and
    /// above the face each have one patch and meet along two segments of
    /// that face: one vertex per patch cannot make that manifold, and the
    /// error is what makes the generator re-sample on another grid.
    #[test]
    fn ambiguous_face_joined_through_one_cell_layer_is_reported() {
        let err = diagonal_pair(-3.0).expect_err("double adjacency");
        assert!(matches!(
            err.topology(),
            Some(quadmesh_core::TopologyError::NonManifoldEdge { .. })
        ));
    }
}

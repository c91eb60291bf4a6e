//! The simplifier's output pinned: digests of what it makes of a few generated meshes (closed,
//! open, genus 1, stretched thin, split and smoothed; the geometric and the quadric
//! priority, a light and a deep simplification, and a labelled one whose refusal counts are
//! pinned too, since they show which refused candidates were tried again). A change to how the
//! simplifier finds its candidates that is meant to be a speed-up only (the same operations in
//! the same order) must leave these alone. Every canonical mesh a trained model has read, and
//! every entry of the training cache (whose key does not name the code), comes out of this
//! simplifier, so a changed line here means retrained models and a cleared cache.

use quadmesh_core::Mesh;
use quadmesh_core::testing::{MeshSpec, cube_sphere, grid, torus};
use quadmesh_ops::{GeometricPriority, Priority, QuadricPriority, SimplifyOptions, simplify};

/// FNV-1a over every live vertex's coordinates and every face's corners.
fn digest(mesh: &Mesh) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for v in mesh.vertices() {
        for c in mesh.position(v).to_array() {
            eat(c.to_bits());
        }
    }
    for f in mesh.faces() {
        for v in mesh.face_vertices(f) {
            eat(v.index() as u64);
        }
    }
    h
}

/// `spec` moved by a fixed pseudo-random jitter of 0.3 of its shortest edge.
fn jittered(mut spec: MeshSpec) -> Mesh {
    let unit: Vec<f64> = (0..997).map(|i| (f64::from(i) * 12.9898).sin()).collect();
    spec.jitter(0.3, &unit);
    spec.mesh()
}

fn simplified(mesh: &Mesh, priority: &mut impl Priority, share: f64) -> u64 {
    let mut m = mesh.clone();
    let target = (share * m.num_edges() as f64) as usize;
    simplify(&mut m, priority, target, &SimplifyOptions::default()).expect("simplify");
    m.check_invariants().expect("valid result");
    digest(&m)
}

/// Faces labelled by the octant of their first corner: label lines in three directions, along
/// which many candidates are refused and re-armed.
fn labelled(mesh: &Mesh) -> (u64, String) {
    let mut m = mesh.clone();
    let labels: Vec<u32> = (0..m.face_capacity())
        .map(|i| {
            m.face(i).map_or(0, |f| {
                let p = m.position(m.face_vertices(f).next().expect("a corner"));
                u32::from(p.x > 0.3) + 2 * u32::from(p.y > 0.1) + 4 * u32::from(p.z > -0.2)
            })
        })
        .collect();
    let mut labels = quadmesh_core::FaceMap::from_vec(labels);
    let target = m.num_edges() / 10;
    let out = quadmesh_ops::simplify_labelled(
        &mut m,
        &mut GeometricPriority::default(),
        target,
        &SimplifyOptions::default(),
        &mut labels,
    )
    .expect("simplify");
    let r = out.refusals;
    let refusals = format!(
        "{} {} {}",
        r.edge_collapses, r.diagonal_collapses, r.doublets
    );
    let mut h = digest(&m);
    for l in labels.as_slice() {
        h = (h ^ u64::from(*l)).wrapping_mul(0x0100_0000_01b3);
    }
    (h, refusals)
}

#[test]
fn the_simplifiers_output_is_pinned() {
    let mut plank = cube_sphere(14, false);
    for q in &mut plank.positions {
        *q *= quadmesh_core::DVec3::new(8.0, 1.0, 0.15);
    }
    let plank = jittered(plank);
    // a coarse cube-sphere (its 8 corners of valence 3) split 1->4, then smoothed
    let split = quadmesh_ops::quadrangulate::split_to_quads(&jittered(cube_sphere(3, true)))
        .expect("a quad mesh splits");
    let refined = quadmesh_ops::subdivide::catmull_clark(&split).expect("and smooths");
    let meshes = [
        ("plank", plank),
        ("refined", refined),
        ("cube-sphere", jittered(cube_sphere(12, true))),
        ("grid", jittered(grid(30, 18))),
        ("torus", jittered(torus(36, 14))),
    ];
    let mut got = Vec::new();
    for (name, mesh) in &meshes {
        let geometric = simplified(mesh, &mut GeometricPriority::default(), 0.3);
        let quadric = simplified(mesh, &mut QuadricPriority::new(mesh, 3.0), 0.2);
        let deep = simplified(mesh, &mut QuadricPriority::new(mesh, 3.0), 0.01);
        let (labelled, refusals) = labelled(mesh);
        got.push(format!(
            "{name} geometric {geometric:016x} quadric {quadric:016x} deep {deep:016x} \
             labelled {labelled:016x} refused {refusals}"
        ));
    }
    let got = got.join("\n");
    println!("{got}");
    assert_eq!(got, PINNED);
}

/// What the simplifier made of these before two speed-ups that were to change nothing (its
/// heap drops the entries of removed elements; an update leaves a queued far edge's key alone),
/// and after them.
const PINNED: &str = "\
plank geometric 22b922004bc4e310 quadric a4b25b7d6d3d18ad deep c8e19291270927bc labelled b7de05870762e74b refused 835 418 48
refined geometric c600b62194bb5401 quadric ce319cfe0e5842a4 deep 3939c1ad2068d34a labelled 0e72820b8ed9c7b3 refused 1276 488 69
cube-sphere geometric d57f457c0d502e13 quadric 0e1ebcb3e2b4fd28 deep 3a14d4404e7afd01 labelled 903f442aa2b016ce refused 1303 546 60
grid geometric 45dd1dd1e22ee27f quadric 14fc350d8f6946fc deep babebc89dfc3d55f labelled 2f4940446f9b03ef refused 1504 890 45
torus geometric e1593f4b1d5e0a68 quadric 975cab0aa8cf49a5 deep cc9ff2a05980311c labelled c829f7dcdb0f880d refused 1054 393 27";

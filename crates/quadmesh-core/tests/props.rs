//! Property tests: generated meshes are valid, round-trip through OBJ and
//! OFF, report the topology their construction implies, and arbitrary face
//! lists never panic the builder.

use proptest::prelude::*;
use quadmesh_core::testing::{arb_quad_mesh, cube_sphere, grid, torus};
use quadmesh_core::{DVec3, Mesh, PolygonSoup, Source, parse_obj, parse_off, write_obj, write_off};

fn roundtrip_obj(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_obj(m, &mut buf).expect("write");
    let soup =
        parse_obj(std::str::from_utf8(&buf).expect("utf8"), &Source::default()).expect("parse");
    Mesh::from_soup(&soup, &Default::default())
        .expect("build")
        .0
}

fn roundtrip_off(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_off(m, &mut buf).expect("write");
    let soup =
        parse_off(std::str::from_utf8(&buf).expect("utf8"), &Source::default()).expect("parse");
    Mesh::from_soup(&soup, &Default::default())
        .expect("build")
        .0
}

#[test]
fn closed_forms() {
    for (spec, v, e, f) in [
        (grid(3, 2), 12, 17, 6),
        (cube_sphere(1, false), 8, 12, 6),
        (cube_sphere(3, true), 56, 108, 54),
        (torus(4, 5), 20, 40, 20),
    ] {
        let m = spec.mesh();
        m.check_invariants().expect("valid");
        assert_eq!((m.num_vertices(), m.num_edges(), m.num_faces()), (v, e, f));
        assert_eq!(m.euler_characteristic(), spec.euler);
        assert_eq!(m.genus(), spec.genus);
    }
    let g = grid(3, 2).mesh();
    assert_eq!(g.num_boundary_edges(), 10);
    assert_eq!(g.num_boundary_loops(), 1);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn generated_meshes_are_valid(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        prop_assert_eq!(m.check_invariants(), Ok(()));
        prop_assert_eq!(m.euler_characteristic(), spec.euler);
        prop_assert_eq!(m.genus(), spec.genus);
        prop_assert_eq!(m.num_components(), spec.components);
        prop_assert_eq!(m.num_boundary_loops(), spec.boundary_loops);
        prop_assert_eq!(m.num_faces(), spec.quads.len());
    }

    #[test]
    fn obj_and_off_round_trip_exactly(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        prop_assert_eq!(&roundtrip_obj(&m), &m);
        prop_assert_eq!(&roundtrip_off(&m), &m);
    }

    #[test]
    fn orient_repairs_random_flips(
        spec in arb_quad_mesh(),
        flips in proptest::collection::vec(any::<bool>(), 1..64),
    ) {
        let m = spec.mesh();
        // Orientation repair keeps the first face of each component as it
        // is: leave those alone, flip any others.
        let (comp, n) = m.components();
        let mut seed_seen = vec![false; n];
        let mut soup = PolygonSoup::from_faces(spec.positions.clone(), &spec.quads);
        let mut flipped = 0;
        for (i, q) in spec.quads.iter().enumerate() {
            let c = comp[m.vertex(q[0] as usize).expect("live").index()] as usize;
            let seed = !seed_seen[c];
            seed_seen[c] = true;
            if !seed && flips[i % flips.len()] {
                soup.flip_face(i);
                flipped += 1;
            }
        }
        let opts = quadmesh_core::BuildOptions { require_quads: true, orient: true };
        let (r, report) = Mesh::from_soup(&soup, &opts).expect("orientable");
        prop_assert_eq!(r.check_invariants(), Ok(()));
        prop_assert_eq!(report.faces_flipped, flipped);
        prop_assert_eq!(&r, &m);
        // Without repair, any flip is refused.
        let plain = Mesh::from_soup(&soup, &Default::default());
        prop_assert_eq!(plain.is_ok(), flipped == 0);
    }

    #[test]
    fn arbitrary_faces_never_panic(
        nv in 0usize..12,
        faces in proptest::collection::vec(proptest::collection::vec(0u32..14, 0..6), 0..12),
        orient in any::<bool>(),
    ) {
        let positions: Vec<DVec3> = (0..nv).map(|i| DVec3::new(i as f64, (i * i) as f64, 0.5)).collect();
        let soup = PolygonSoup::from_faces(positions, &faces);
        for require_quads in [true, false] {
            let opts = quadmesh_core::BuildOptions { require_quads, orient };
            if let Ok((m, _)) = Mesh::from_soup(&soup, &opts) {
                prop_assert_eq!(m.check_connectivity(), Ok(()));
                if require_quads {
                    prop_assert_eq!(m.check_invariants(), Ok(()));
                }
            }
        }
    }

    /// With each corner's edge given as a key (any injective renaming of the edges, here
    /// by a seeded shuffle), the keyed builder makes `from_soup`'s mesh id for id; keys that
    /// put one key on two edges, or two keys on one edge, are refused and never make a mesh.
    #[test]
    fn keyed_soup_is_from_soup(spec in arb_quad_mesh(), seed in any::<u64>(), which in any::<prop::sample::Index>()) {
        let soup = PolygonSoup::from_faces(spec.positions.clone(), &spec.quads);
        let (want, _) = Mesh::from_soup(&soup, &Default::default()).expect("generated meshes build");
        // Per corner, its edge in the built mesh (the face's half-edges start at its first
        // corner, as from_soup builds it).
        let mut edge_of_corner = Vec::new();
        for f in want.faces() {
            for h in want.face_halfedges(f) {
                edge_of_corner.push(h.edge().index() as u32);
            }
        }
        let ne = want.num_edges();
        let mut rename: Vec<u32> = (0..2 * ne as u32).collect();
        let mut state = seed | 1;
        for i in (1..rename.len()).rev() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            rename.swap(i, (state % (i as u64 + 1)) as usize);
        }
        let keys: Vec<u32> = edge_of_corner.iter().map(|&e| rename[e as usize]).collect();
        for require_quads in [true, false] {
            let got = Mesh::from_keyed_soup(&soup, &keys, 2 * ne, require_quads).expect("keyed build");
            prop_assert_eq!(&got, &want);
        }
        // One corner's key changed to another edge's, or (on an edge of two faces, whose
        // other corner keeps the old key) to a fresh key: refused.
        let c = which.index(keys.len());
        let shared = keys.iter().filter(|&&k| k == keys[c]).count() == 2;
        let other = keys[(c + 1) % keys.len()];
        for bad in [Some(other), shared.then_some(rename[ne + c % ne])].into_iter().flatten() {
            if bad == keys[c] {
                continue;
            }
            let mut wrong = keys.clone();
            wrong[c] = bad;
            let got = Mesh::from_keyed_soup(&soup, &wrong, 2 * ne, true);
            prop_assert!(got.is_err(), "corner {} given key {} built a mesh", c, bad);
        }
        // Too few keys, a key out of range, or too many keys for the corners: refused.
        prop_assert!(Mesh::from_keyed_soup(&soup, &keys[1..], 2 * ne, true).is_err());
        prop_assert!(Mesh::from_keyed_soup(&soup, &keys, 1, true).is_err());
        prop_assert!(Mesh::from_keyed_soup(&soup, &keys, 16 * keys.len() + 1, true).is_err());
    }

    #[test]
    fn arbitrary_keyed_faces_never_panic(
        nv in 0usize..12,
        faces in proptest::collection::vec(proptest::collection::vec(0u32..14, 0..6), 0..12),
        keys in proptest::collection::vec(0u32..40, 0..72),
        num_keys in 0usize..48,
    ) {
        let positions: Vec<DVec3> = (0..nv).map(|i| DVec3::new(i as f64, (i * i) as f64, 0.5)).collect();
        let soup = PolygonSoup::from_faces(positions, &faces);
        let n = soup.corners.len();
        let keys = &keys[..n.min(keys.len())];
        for require_quads in [true, false] {
            if let Ok(m) = Mesh::from_keyed_soup(&soup, keys, num_keys, require_quads) {
                prop_assert_eq!(m.check_connectivity(), Ok(()));
                if require_quads {
                    prop_assert_eq!(m.check_invariants(), Ok(()));
                }
            }
        }
    }
}

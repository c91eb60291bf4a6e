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
}

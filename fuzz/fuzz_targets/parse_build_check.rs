//! bytes -> parse_obj / parse_off -> Mesh::from_soup (every option) ->
//! check_invariants, plus the queries later stages use (the edge features
//! must be finite and in range), plus a write/read round trip that must give
//! back the identical mesh.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quadmesh_core::{
    BuildOptions, Mesh, PolygonSoup, Source, parse_obj, parse_off, quality_report, write_obj,
    write_off,
};

fn round_trip(m: &Mesh, require_quads: bool) {
    let opts = BuildOptions {
        require_quads,
        orient: false,
    };
    let src = Source::default();
    let mut obj = Vec::new();
    write_obj(m, &mut obj).expect("write_obj to memory");
    let text = std::str::from_utf8(&obj).expect("write_obj writes UTF-8");
    let soup = parse_obj(text, &src).expect("written OBJ parses");
    let (back, _) = Mesh::from_soup(&soup, &opts).expect("written OBJ builds");
    assert_eq!(&back, m, "OBJ round trip changed the mesh");
    let mut off = Vec::new();
    write_off(m, &mut off).expect("write_off to memory");
    let text = std::str::from_utf8(&off).expect("write_off writes UTF-8");
    let soup = parse_off(text, &src).expect("written OFF parses");
    let (back, _) = Mesh::from_soup(&soup, &opts).expect("written OFF builds");
    assert_eq!(&back, m, "OFF round trip changed the mesh");
}

/// The network's view of the mesh: every feature finite and in range, the
/// stencil pointing at real rows.
fn check_features(m: &Mesh) {
    let d = quadmesh_features::compute(m);
    let n = m.num_edges();
    assert_eq!(d.features.len(), quadmesh_features::NUM_FEATURES * n);
    for (i, x) in d.features.iter().enumerate() {
        assert!(x.is_finite(), "feature {i} is {x}");
        let c = i % quadmesh_features::NUM_FEATURES;
        if c < 5 {
            assert!((-1e-5..=3.1416).contains(x), "channel {c} is {x}");
        } else {
            assert!(*x > 0.0 && *x <= 1.001e3, "ratio {x}");
        }
    }
    assert!(d.stencil.iter().all(|&k| k >= -1 && (k as i64) < n as i64));
}

fn build_all(soup: &PolygonSoup) {
    for require_quads in [true, false] {
        for orient in [false, true] {
            let opts = BuildOptions {
                require_quads,
                orient,
            };
            let Ok((m, report)) = Mesh::from_soup(soup, &opts) else {
                continue;
            };
            if let Err(v) = m.check_connectivity() {
                panic!("built mesh breaks an invariant: {v}");
            }
            if require_quads && let Err(v) = m.check_invariants() {
                panic!("built quad mesh breaks an invariant: {v}");
            }
            assert_eq!(
                report.vertex_remap.len(),
                soup.positions.len(),
                "remap covers every input vertex"
            );
            assert_eq!(
                m.num_vertices() + report.unused_vertices_dropped,
                soup.positions.len()
            );
            let chi = m.euler_characteristic();
            let loops = m.num_boundary_loops() as i64;
            let comps = m.num_components() as i64;
            let genus = m.genus();
            assert!(genus >= 0, "negative genus");
            assert_eq!(chi, 2 * comps - 2 * genus - loops, "Euler-Poincare");
            let _ = quality_report(&m);
            let _ = m.bounding_box();
            check_features(&m);
            round_trip(&m, require_quads);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let src = Source::default();
    if let Ok(soup) = parse_obj(text, &src) {
        build_all(&soup);
    }
    if let Ok(soup) = parse_off(text, &src) {
        build_all(&soup);
    }
});

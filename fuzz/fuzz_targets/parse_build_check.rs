//! bytes -> parse_obj / parse_off -> Mesh::from_soup (every option) ->
//! check_invariants, plus the queries later stages use, plus a write/read
//! round trip that must give back the identical mesh.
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

//! `predict` on a mesh that is not pure-quad: converted on the fly to about the size of the
//! model's training meshes (quadmesh-train's `input` module), and said so.

mod common;

use quadmesh_core::testing::cube_sphere;
use quadmesh_train::input::read_for_model;
use quadmesh_train::{ModelMeta, default_device, predict, train};

#[test]
fn a_triangle_mesh_is_converted_to_the_models_size() {
    let dir = common::temp_dir("input");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let mut config = common::tiny_config(&root, &dir.join("cache"), 1);
    config.run.out = dir.join("run");
    config.run.export_pooled = 0;
    train(&config, false, &default_device()).expect("train");
    let meta = ModelMeta::load(&dir.join("run/last/model.json")).expect("model.json");
    let edges = meta
        .train_edges
        .expect("the training meshes' size is recorded");
    assert!(edges > 0);

    // 6 x 4 x 4 quads = 96 quads as 192 triangles: pairing gives 96 quads (192 edges),
    // brought to the model's size (within the rule's factors).
    let tri = dir.join("sphere.obj");
    let triangles = common::write_triangulated(&cube_sphere(4, true).mesh(), &tri);
    let (mesh, conversion) = read_for_model(&tri, Some(edges)).expect("converted");
    let conversion = conversion.expect("a triangle mesh is converted");
    assert_eq!(conversion.input_faces, triangles);
    assert_eq!(conversion.input_non_quads, triangles);
    assert_eq!(conversion.edges, mesh.num_edges());
    assert!(mesh.faces().all(|f| mesh.face_vertices(f).count() == 4));
    assert!(
        mesh.num_edges() * 2 >= edges && mesh.num_edges() * 2 <= edges * 3,
        "{} edges for a model of {edges}",
        mesh.num_edges()
    );
    assert!(
        conversion.to_string().contains("triangle pairing"),
        "{conversion}"
    );
    // Far more edges than the model's: split, not simplified; far fewer: simplified.
    let (small, c) = read_for_model(&tri, Some(192 * 8)).expect("split");
    assert!(c.expect("converted").steps.contains("1->4 split"));
    assert!(small.num_edges() >= 192 * 4);
    let (big, c) = read_for_model(&tri, Some(60)).expect("simplified");
    assert!(
        c.expect("converted")
            .steps
            .contains("simplification to 60 edges")
    );
    assert!(big.num_edges() <= 60);
    // A model that records no size: pairing alone.
    let (paired, c) = read_for_model(&tri, None).expect("paired");
    assert_eq!(c.expect("converted").steps, "triangle pairing");
    assert_eq!(paired.num_edges(), 192);
    // A pure-quad file is read as it is.
    let quad = root.join("ball/test/m0.obj");
    assert!(
        read_for_model(&quad, Some(edges))
            .expect("quad")
            .1
            .is_none()
    );

    // predict takes the triangle mesh and says how it was converted.
    let (_, predictions) =
        predict(&dir.join("run"), &[tri, quad], &default_device()).expect("predict");
    assert!(predictions[0].class.is_some());
    assert!(predictions[0].converted.is_some());
    assert!(predictions[1].converted.is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

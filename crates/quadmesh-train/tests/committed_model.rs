//! The trained model committed under `models/` loads and predicts, on a triangle mesh made
//! here (converted on the fly) and on a pure-quad one.

mod common;

use std::path::{Path, PathBuf};

use quadmesh_core::testing::cube_sphere;
use quadmesh_train::{default_device, predict};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn the_committed_shrec11_model_predicts_a_triangle_mesh() {
    let model = repo().join("models/shrec11-pair");
    let dir = std::env::temp_dir().join(format!("quadmesh-committed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("mkdir");
    let tri = dir.join("sphere.obj");
    // 6 x 3 x 3 quads as 108 triangles: pairing gives 108 edges, which the model's
    // canonical re-tessellation brings to about its 500.
    common::write_triangulated(&cube_sphere(3, true).mesh(), &tri);
    let quad = dir.join("quad.obj");
    quadmesh_core::write_mesh(&cube_sphere(5, true).mesh(), &quad).expect("write");
    let (meta, predictions) = predict(&model, &[tri, quad], &default_device()).expect("predict");
    assert_eq!(meta.classes.len(), 30);
    assert_eq!(meta.train_edges, Some(500));
    assert!(meta.classes.iter().any(|c| c == "two_balls"));
    for p in &predictions {
        let class = p.class.as_deref().expect("a class");
        assert!(meta.classes.iter().any(|c| c == class));
        assert_eq!(p.probabilities.len(), 30);
        let sum: f32 = p.probabilities.iter().sum();
        assert!((sum - 1.0).abs() < 1e-4, "{sum}");
    }
    // The triangle mesh was converted (to about the model's 500 edges), the quad one not.
    let c = predictions[0].converted.as_ref().expect("converted");
    assert!(c.edges >= 250 && c.edges <= 750, "{c}");
    assert_eq!(meta.model.canonical_edges, 500);
    assert!(
        c.steps.contains("canonical re-tessellation to 500 edges"),
        "{c}"
    );
    assert!(predictions[1].converted.is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A saved model whose canonical step's keys are out of range (a hand-edited `model.json`) is
/// refused when it is loaded, naming the file and the key, rather than predicting through an
/// altered step.
#[test]
fn a_model_json_with_a_bad_canonical_key_is_refused_naming_it() {
    let text = std::fs::read_to_string(repo().join("models/shrec11-pair/model.json"))
        .expect("the committed model.json");
    let dir = common::temp_dir("bad-model-json");
    for (key, value) in [
        ("canonical_quadric", serde_json::json!(-3.0)),
        ("canonical_refine", serde_json::json!(-1.0)),
        ("canonical_edges", serde_json::json!(8)),
    ] {
        let mut json: serde_json::Value = serde_json::from_str(&text).expect("json");
        json["model"][key] = value;
        let path = dir.join(format!("{key}.json"));
        std::fs::write(&path, json.to_string()).expect("write");
        let err = quadmesh_train::ModelMeta::load(&path).expect_err("refused");
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("model.{key}")) && msg.contains(&path.display().to_string()),
            "{msg}"
        );
    }
    assert!(
        quadmesh_train::ModelMeta::load(&repo().join("models/shrec11-pair/model.json")).is_ok()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

//! MeshPool and MeshUnpool with the real topology provider ([`MeshTopology`]):
//! quadmesh-ops' edge collapses on real quad meshes.

use burn::prelude::*;
use quadmesh_core::Mesh;
use quadmesh_core::testing::{cube_sphere, torus};
use quadmesh_nn::{MeshClassifierConfig, MeshPool, StencilBatch};
use quadmesh_train::MeshTopology;
use rand::{Rng as _, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn test_device() -> Device {
    quadmesh_train::default_device()
}

fn meshes() -> Vec<Mesh> {
    vec![
        cube_sphere(8, true).mesh(),
        torus(20, 12).mesh(),
        cube_sphere(5, true).mesh(),
    ]
}

fn random_rows(rng: &mut ChaCha8Rng, n: usize, c: usize, device: &Device) -> (Tensor<2>, Vec<f32>) {
    let v: Vec<f32> = (0..n * c).map(|_| rng.random_range(-2.0..2.0)).collect();
    (
        Tensor::<1>::from_floats(v.as_slice(), device).reshape([n, c]),
        v,
    )
}

fn to_vec(x: Tensor<2>) -> Vec<f32> {
    x.into_data().try_to_vec::<f32>().expect("f32 data")
}

fn stencils_of(meshes: &[Mesh], device: &Device) -> StencilBatch {
    let s: Vec<Vec<i32>> = meshes
        .iter()
        .map(|m| quadmesh_features::compute(m).stencil)
        .collect();
    StencilBatch::from_vecs(&s, device).expect("valid stencils")
}

/// After every pooling layer each pooled mesh is valid and pure quad, has the
/// edge count the stencil reports, its stencil equals the features crate's,
/// its groups never undershoot the target, and the pooled features equal the
/// group means recomputed by a naive loop.
#[test]
fn pooled_meshes_are_valid_and_features_are_group_means() {
    let device = test_device();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let input = meshes();
    let c = 5;
    let n: usize = input.iter().map(Mesh::num_edges).sum();
    let (mut x, mut xv) = random_rows(&mut rng, n, c, &device);
    let mut st = stencils_of(&input, &device);
    let mut topo = MeshTopology::new(input);
    for (layer, target) in [500usize, 350, 200].into_iter().enumerate() {
        let pool = MeshPool { target, layer };
        let before: Vec<usize> = topo.meshes().iter().map(Mesh::num_edges).collect();
        let out = pool.forward(x, &st, &mut topo).expect("pooling works");
        let yv = to_vec(out.x.clone());
        let mut row_in = 0;
        let mut row_out = 0;
        for (m, mesh) in topo.meshes().iter().enumerate() {
            mesh.check_invariants().expect("pooled mesh is valid");
            assert!(mesh.is_pure_quad());
            let outcome = &topo.outcomes()[layer][m];
            assert_eq!(outcome.edges_out, mesh.num_edges());
            assert!(
                mesh.num_edges() >= target.min(before[m]),
                "never below the target"
            );
            assert_eq!(
                out.stencils.segments().counts()[m],
                mesh.num_edges(),
                "stencil rows = pooled edges"
            );
            // naive group means
            let mut sum = vec![0.0f64; mesh.num_edges() * c];
            let mut count = vec![0usize; mesh.num_edges()];
            for (i, &g) in outcome.group_of.iter().enumerate() {
                count[g as usize] += 1;
                for k in 0..c {
                    sum[g as usize * c + k] += f64::from(xv[(row_in + i) * c + k]);
                }
            }
            for g in 0..mesh.num_edges() {
                assert!(
                    count[g] >= 1,
                    "every output edge stands for at least itself"
                );
                for k in 0..c {
                    let want = sum[g * c + k] / count[g] as f64;
                    let got = f64::from(yv[(row_out + g) * c + k]);
                    assert!(
                        (want - got).abs() < 1e-5,
                        "mesh {m} edge {g} channel {k}: {got} vs {want}"
                    );
                }
            }
            row_in += before[m];
            row_out += mesh.num_edges();
        }
        let expected: Vec<Vec<i32>> = topo
            .meshes()
            .iter()
            .map(|m| quadmesh_features::compute(m).stencil)
            .collect();
        let rebuilt = StencilBatch::from_vecs(&expected, &device).expect("stencils");
        assert_eq!(
            to_int(out.stencils.gather_p().clone()),
            to_int(rebuilt.gather_p().clone()),
            "provider stencil equals the features crate's"
        );
        x = out.x;
        xv = yv;
        st = out.stencils;
    }
}

fn to_int(t: Tensor<1, Int>) -> Vec<i64> {
    t.into_data()
        .convert::<i64>()
        .try_to_vec::<i64>()
        .expect("int data")
}

/// Pool then unpool of a constant signal returns that constant on every
/// restored edge.
#[test]
fn pool_then_unpool_of_a_constant_is_the_constant() {
    let device = test_device();
    let input = meshes();
    let n: usize = input.iter().map(Mesh::num_edges).sum();
    let st = stencils_of(&input, &device);
    let mut topo = MeshTopology::new(input);
    let x = Tensor::<2>::ones([n, 3], &device) * 2.5;
    let out = MeshPool {
        target: 400,
        layer: 0,
    }
    .forward(x, &st, &mut topo)
    .expect("pool");
    let back = to_vec(out.plan.unpool(out.x));
    assert_eq!(back.len(), n * 3);
    assert!(back.iter().all(|&v| (v - 2.5).abs() < 1e-6));
}

/// The classifier on real meshes: a batch gives each mesh's output alone,
/// and a 12-edge cube with pooling targets above its size passes through.
#[test]
fn classifier_batch_equals_each_mesh_alone_with_real_pooling() {
    let device = test_device();
    let config = MeshClassifierConfig::new(3)
        .with_channels(vec![8, 16])
        .with_pool_targets(vec![600, 300])
        .with_fc_hidden(10)
        .with_norm_groups(4);
    let model = config.init(&device).expect("model");
    let mut all = meshes();
    all.push(cube_sphere(1, false).mesh()); // 12 edges, targets above its size
    let feats: Vec<Vec<f32>> = all
        .iter()
        .map(|m| quadmesh_features::compute(m).features)
        .collect();
    let run = |ms: &[Mesh], fs: &[Vec<f32>]| -> Vec<f32> {
        let flat: Vec<f32> = fs.concat();
        let n = flat.len() / 7;
        let x = Tensor::<1>::from_floats(flat.as_slice(), &device).reshape([n, 7]);
        let st = stencils_of(ms, &device);
        let mut topo = MeshTopology::new(ms.to_vec());
        to_vec(model.forward(x, &st, &mut topo).expect("forward"))
    };
    let batch = run(&all, &feats);
    for m in 0..all.len() {
        let alone = run(&all[m..=m], &feats[m..=m]);
        for k in 0..3 {
            assert!(
                (batch[m * 3 + k] - alone[k]).abs() < 1e-4,
                "mesh {m} logit {k}"
            );
        }
    }
}

//! MeshConv against a naive per-edge loop, order invariance, batching, stencil validation.

mod common;

use common::{Rng, random_stencil, tensor2, test_device, values};
use quadmesh_nn::{MeshConv, MeshConvConfig, NnError, StencilBatch};

/// Naive MeshConv: build each edge's 7C stack and multiply by the `[7C, C_out]` weight.
fn naive(x: &[f64], c: usize, stencil: &[i32], w: &[f64], b: &[f64], co: usize) -> Vec<f64> {
    let edges = stencil.len() / 6;
    let row = |n: i32| -> Vec<f64> {
        if n < 0 {
            vec![0.0; c]
        } else {
            x[n as usize * c..(n as usize + 1) * c].to_vec()
        }
    };
    let mut out = vec![0.0; edges * co];
    for e in 0..edges {
        let s = &stencil[e * 6..e * 6 + 6];
        let mut stack = x[e * c..(e + 1) * c].to_vec();
        for k in 0..3 {
            let (p, q) = (row(s[k]), row(s[k + 3]));
            stack.extend(p.iter().zip(&q).map(|(p, q)| p + q));
        }
        for k in 0..3 {
            let (p, q) = (row(s[k]), row(s[k + 3]));
            stack.extend(p.iter().zip(&q).map(|(p, q)| (p - q).abs()));
        }
        for o in 0..co {
            out[e * co + o] = b[o] + (0..7 * c).map(|i| stack[i] * w[i * co + o]).sum::<f64>();
        }
    }
    out
}

fn conv_params(conv: &MeshConv) -> (Vec<f64>, Vec<f64>) {
    let w = values(conv.weight.val());
    let b = conv
        .bias
        .as_ref()
        .map_or_else(Vec::new, |b| values(b.val()));
    (w, b)
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * (1.0 + y.abs()),
            "entry {i}: {x} vs {y}"
        );
    }
}

#[test]
fn conv_matches_naive_loop() {
    let device = test_device();
    let mut rng = Rng::new(1);
    let (edges, c, co) = (37, 5, 6);
    let stencil = random_stencil(&mut rng, edges);
    let x = rng.normals(edges * c);
    // Non-trivial bias: the default starts at zero.
    let conv = MeshConvConfig::new(c, co)
        .with_initializer(burn::nn::Initializer::Normal {
            mean: 0.0,
            std: 0.5,
        })
        .init(&device);
    let conv = MeshConv {
        bias: Some(burn::module::Param::from_tensor(
            burn::prelude::Tensor::from_data(
                burn::prelude::TensorData::new(rng.normals(co), [co]),
                &device,
            ),
        )),
        ..conv
    };
    let (w, b) = conv_params(&conv);
    let batch = StencilBatch::new(&[&stencil], &device).expect("valid stencil");
    let expected = naive(&x, c, &stencil, &w, &b, co);
    let got = values(conv.forward(tensor2(x.clone(), edges, c, &device), &batch));
    assert_close(&got, &expected, 1e-4);
    let stacked = values(conv.forward_stacked(tensor2(x, edges, c, &device), &batch));
    assert_close(&stacked, &expected, 1e-4);
}

#[test]
fn conv_is_invariant_to_swapping_halfedge_and_twin() {
    let device = test_device();
    let mut rng = Rng::new(2);
    let (edges, c, co) = (50, 4, 8);
    let stencil = random_stencil(&mut rng, edges);
    let swapped: Vec<i32> = stencil
        .chunks(6)
        .flat_map(|s| [s[3], s[4], s[5], s[0], s[1], s[2]])
        .collect();
    assert_ne!(stencil, swapped);
    let conv = MeshConvConfig::new(c, co).init(&device);
    let x = rng.normals(edges * c);
    let a = StencilBatch::new(&[&stencil], &device).expect("valid");
    let b = StencilBatch::new(&[&swapped], &device).expect("valid");
    let ya = values(conv.forward(tensor2(x.clone(), edges, c, &device), &a));
    let yb = values(conv.forward(tensor2(x, edges, c, &device), &b));
    assert_eq!(
        ya, yb,
        "sum and |difference| are symmetric, so exactly equal"
    );
}

#[test]
fn conv_batch_equals_each_mesh_alone() {
    let device = test_device();
    let mut rng = Rng::new(3);
    let (c, co) = (3, 5);
    let sizes = [12, 30, 7];
    let stencils: Vec<Vec<i32>> = sizes.iter().map(|&e| random_stencil(&mut rng, e)).collect();
    let xs: Vec<Vec<f64>> = sizes.iter().map(|&e| rng.normals(e * c)).collect();
    let conv = MeshConvConfig::new(c, co).init(&device);
    let batch = StencilBatch::from_vecs(&stencils, &device).expect("valid");
    let all: Vec<f64> = xs.concat();
    let total: usize = sizes.iter().sum();
    let y = values(conv.forward(tensor2(all, total, c, &device), &batch));
    let mut row = 0;
    for ((s, x), &e) in stencils.iter().zip(&xs).zip(&sizes) {
        let alone = StencilBatch::new(&[s], &device).expect("valid");
        let ya = values(conv.forward(tensor2(x.clone(), e, c, &device), &alone));
        assert_close(&y[row * co..(row + e) * co], &ya, 1e-5);
        row += e;
    }
    assert_eq!(batch.segments().offsets(), &[0, 12, 42, 49]);
}

#[test]
fn stencil_batch_rejects_bad_input() {
    let device = test_device();
    let short = [0i32, 1, 2];
    assert!(matches!(
        StencilBatch::new(&[&short], &device),
        Err(NnError::StencilLength { mesh: 0, len: 3 })
    ));
    let ok = [1i32, -1, -1, -1, -1, -1, 0, -1, -1, -1, -1, -1];
    let bad = [1i32, -1, -1, -1, -1, 2, 0, -1, -1, -1, -1, -1];
    assert!(matches!(
        StencilBatch::new(&[&ok, &bad], &device),
        Err(NnError::NeighbourOutOfRange {
            mesh: 1,
            edge: 0,
            slot: 5,
            value: 2,
            edges: 2
        })
    ));
    let neg = [1i32, -2, -1, -1, -1, -1, 0, -1, -1, -1, -1, -1];
    assert!(StencilBatch::new(&[&neg], &device).is_err());
}

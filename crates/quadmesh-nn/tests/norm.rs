//! Per-mesh group norm against Burn's GroupNorm; batch norm over live rows; the torus
//! stencil used by the benches.

mod common;

use burn::nn::{BatchNormConfig, GroupNormConfig};
use burn::prelude::*;
use common::{Rng, tensor2, test_device, torus_stencil, values};
use quadmesh_nn::{MeshConvConfig, MeshGroupNormConfig, NnError, RowSegments, StencilBatch};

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
fn mesh_group_norm_equals_burn_group_norm_per_mesh() {
    let device = test_device();
    let mut rng = Rng::new(40);
    let (c, groups) = (8, 4);
    let counts = [11usize, 5, 20];
    let total: usize = counts.iter().sum();
    let x = rng.normals(total * c);
    let seg = RowSegments::from_counts(&counts, &device);
    let ours = MeshGroupNormConfig::new(groups, c)
        .init(&device)
        .expect("divisible");
    let y = values(ours.forward(tensor2(x.clone(), total, c, &device), &seg));
    let burn_gn = GroupNormConfig::new(groups, c).init(&device);
    let mut row = 0;
    for &n in &counts {
        // One unpadded mesh as [1, C, E].
        let xm = tensor2(x[row * c..(row + n) * c].to_vec(), n, c, &device);
        let ym = burn_gn.forward(xm.transpose().unsqueeze_dim::<3>(0));
        let ym: Tensor<2> = ym.squeeze_dim(0);
        assert_close(&y[row * c..(row + n) * c], &values(ym.transpose()), 1e-4);
        row += n;
    }
}

#[test]
fn group_norm_rejects_indivisible_channels() {
    let device = test_device();
    assert!(matches!(
        MeshGroupNormConfig::new(16, 24).init(&device),
        Err(NnError::Groups {
            channels: 24,
            groups: 16
        })
    ));
}

#[test]
fn batch_norm_on_rows_normalises_each_channel_over_all_live_edges() {
    let device = test_device().autodiff();
    let mut rng = Rng::new(41);
    let (n, c) = (50, 3);
    let x: Vec<f64> = rng.normals(n * c).iter().map(|v| 3.0 * v + 1.0).collect();
    let bn = BatchNormConfig::new(c).init(&device);
    let y = values(bn.forward(tensor2(x, n, c, &device)));
    for k in 0..c {
        let col: Vec<f64> = (0..n).map(|r| y[r * c + k]).collect();
        let mean = col.iter().sum::<f64>() / n as f64;
        let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 1e-4 && (var - 1.0).abs() < 1e-3,
            "channel {k}: {mean} {var}"
        );
    }
}

#[test]
fn torus_stencil_is_consistent_and_conv_keeps_constants_constant() {
    let (nu, nv) = (5, 4);
    let s = torus_stencil(nu, nv);
    let edges = 2 * nu * nv;
    // Every edge is a neighbour exactly 6 times (3 per face, 2 faces), never of itself.
    let mut seen = vec![0; edges];
    for (i, &n) in s.iter().enumerate() {
        assert!(n >= 0 && n as usize != i / 6);
        seen[n as usize] += 1;
    }
    assert!(seen.iter().all(|&k| k == 6));
    // b is opposite e in its first face, f in its second: a face's two opposite pairs.
    for e in 0..edges {
        let b = s[e * 6 + 1] as usize;
        assert!(s[b * 6 + 1] as usize == e || s[b * 6 + 4] as usize == e);
    }
    let device = test_device();
    let conv = MeshConvConfig::new(2, 3).init(&device);
    let st = StencilBatch::new(&[&s], &device).expect("valid");
    let y = values(conv.forward(Tensor::<2>::ones([edges, 2], &device), &st));
    for r in 1..edges {
        assert_close(&y[r * 3..r * 3 + 3], &y[0..3], 1e-6);
    }
}

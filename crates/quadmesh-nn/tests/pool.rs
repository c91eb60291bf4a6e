//! Group averaging, unpooling, MeshPool with a provider, and plan validation.

mod common;

use burn::prelude::*;
use common::{PairMerge, Rng, random_stencil, tensor2, test_device, values};
use quadmesh_nn::{BoxError, MeshPool, NnError, PoolPlan, PoolPlanPart, StencilBatch, group_mean};

#[test]
fn group_mean_matches_naive() {
    let device = test_device();
    let mut rng = Rng::new(10);
    let (n_in, n_out, c) = (40, 13, 3);
    // Every group gets at least one row, the rest at random.
    let mut group_of: Vec<u32> = (0..n_out as u32).collect();
    group_of.extend((n_out..n_in).map(|_| rng.below(n_out) as u32));
    let x = rng.normals(n_in * c);
    let got = values(
        group_mean(tensor2(x.clone(), n_in, c, &device), &group_of, n_out).expect("partition"),
    );
    let mut sum = vec![0.0; n_out * c];
    let mut count = vec![0.0; n_out];
    for (i, &g) in group_of.iter().enumerate() {
        count[g as usize] += 1.0;
        for k in 0..c {
            sum[g as usize * c + k] += x[i * c + k];
        }
    }
    for g in 0..n_out {
        for k in 0..c {
            let want = sum[g * c + k] / count[g];
            assert!(
                (got[g * c + k] - want).abs() < 1e-5,
                "group {g} channel {k}"
            );
        }
    }
}

#[test]
fn pool_then_unpool_of_a_constant_is_the_constant() {
    let device = test_device();
    let mut rng = Rng::new(11);
    let groups_a: Vec<u32> = (0..20).map(|i| i / 2).collect();
    let groups_b: Vec<u32> = (0..9)
        .map(|i| if i < 3 { i } else { rng.below(3) as u32 })
        .collect();
    let plan = PoolPlan::new(&[&groups_a, &groups_b], &[10, 3], &device).expect("partition");
    assert_eq!((plan.num_in(), plan.num_out()), (29, 13));
    let c = 4;
    let x = Tensor::<2>::full([29, c], 2.5, &device);
    let pooled = plan.mean(x);
    assert_eq!(pooled.dims(), [13, c]);
    assert!(
        values(pooled.clone())
            .iter()
            .all(|&v| (v - 2.5).abs() < 1e-6)
    );
    let back = values(plan.unpool(pooled));
    assert_eq!(back.len(), 29 * c);
    assert!(back.iter().all(|&v| (v - 2.5).abs() < 1e-6));
}

#[test]
fn plan_rejects_non_partitions() {
    let device = test_device();
    assert!(matches!(
        PoolPlan::new(&[&[0, 0, 2]], &[3], &device),
        Err(NnError::EmptyGroup { mesh: 0, group: 1 })
    ));
    assert!(matches!(
        PoolPlan::new(&[&[0, 1], &[0, 3]], &[2, 2], &device),
        Err(NnError::GroupOutOfRange {
            mesh: 1,
            row: 1,
            group: 3,
            n_out: 2
        })
    ));
    let x = Tensor::<2>::zeros([3, 2], &device);
    assert!(matches!(
        group_mean(x, &[0, 0], 1),
        Err(NnError::GroupOfLength { .. })
    ));
}

#[test]
fn mesh_pool_passes_squared_norms_and_follows_the_provider() {
    let device = test_device();
    let mut rng = Rng::new(12);
    let sizes = [24usize, 16];
    let stencils: Vec<Vec<i32>> = sizes.iter().map(|&e| random_stencil(&mut rng, e)).collect();
    let batch = StencilBatch::from_vecs(&stencils, &device).expect("valid");
    let c = 3;
    let x = rng.normals(40 * c);
    let mut provider = PairMerge::new(stencils, true);
    let out = MeshPool {
        target: 14,
        layer: 0,
    }
    .forward(tensor2(x.clone(), 40, c, &device), &batch, &mut provider)
    .expect("pool");
    assert_eq!(provider.seen.len(), 2);
    for (layer, mesh, prio) in &provider.seen {
        assert_eq!(*layer, 0);
        let start = if *mesh == 0 { 0 } else { 24 };
        for (e, &p) in prio.iter().enumerate() {
            let r = &x[(start + e) * c..(start + e + 1) * c];
            let want: f64 = r.iter().map(|v| v * v).sum();
            assert!((f64::from(p) - want).abs() < 1e-4 * (1.0 + want));
        }
    }
    let counts = out.stencils.segments().counts();
    assert!(counts[0] >= 14 && counts[0] < 24, "{counts:?}");
    assert_eq!(counts[1], 14.max(counts[1]));
    assert_eq!(out.x.dims(), [counts.iter().sum::<usize>(), c]);
    assert_eq!(out.plan.num_in(), 40);
}

#[test]
fn closure_provider_and_its_errors() {
    let device = test_device();
    let stencil: Vec<i32> = vec![1, -1, -1, -1, -1, -1, 0, -1, -1, -1, -1, -1];
    let batch = StencilBatch::new(&[&stencil], &device).expect("valid");
    let mut merge_all =
        |_m: usize, _l: usize, _t: usize, _p: &[f32]| -> Result<PoolPlanPart, BoxError> {
            Ok(PoolPlanPart {
                stencil: vec![-1; 6],
                group_of: vec![0, 0],
            })
        };
    let x = tensor2(vec![1.0, 2.0, 3.0, 4.0], 2, 2, &device);
    let out = MeshPool {
        target: 1,
        layer: 3,
    }
    .forward(x.clone(), &batch, &mut merge_all)
    .expect("pool");
    assert_eq!(values(out.x), vec![2.0, 3.0]);
    let mut failing =
        |_m: usize, _l: usize, _t: usize, _p: &[f32]| -> Result<PoolPlanPart, BoxError> {
            Err("queue ran out of edges".into())
        };
    assert!(matches!(
        MeshPool {
            target: 1,
            layer: 3
        }
        .forward(x.clone(), &batch, &mut failing),
        Err(NnError::Topology {
            mesh: 0,
            layer: 3,
            ..
        })
    ));
    let mut wrong_len =
        |_m: usize, _l: usize, _t: usize, _p: &[f32]| -> Result<PoolPlanPart, BoxError> {
            Ok(PoolPlanPart {
                stencil: vec![-1; 6],
                group_of: vec![0],
            })
        };
    assert!(matches!(
        MeshPool {
            target: 1,
            layer: 0
        }
        .forward(x, &batch, &mut wrong_len),
        Err(NnError::GroupOfLength {
            mesh: 0,
            expected: 2,
            found: 1
        })
    ));
}

//! Central finite-difference gradient checks in f64.
//!
//! This test binary configures the CPU device's default float type to f64 once, before any
//! tensor exists (device settings are global and can be set only once per process), so every
//! tensor here, parameters included, is f64. Both flex and ndarray support f64.

mod common;

use std::sync::Once;

use burn::module::Param;
use burn::prelude::*;
use burn::tensor::FloatDType;
use common::{Rng, random_stencil, values};
use quadmesh_nn::{MeshConv, MeshGroupNormConfig, PoolPlan, RowSegments, StencilBatch};

fn f64_device() -> Device {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        let mut device = common::test_device();
        device
            .configure(FloatDType::F64)
            .expect("f64 is supported by the CPU backends");
    });
    let device = common::test_device();
    assert_eq!(
        Tensor::<1>::zeros([1], &device).dtype(),
        burn::tensor::DType::F64
    );
    device
}

fn t2(v: &[f64], r: usize, c: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v.to_vec(), [r, c]), device)
}

/// Compares an analytic gradient with central differences of `f` at `x`.
fn check(name: &str, x: &[f64], analytic: &[f64], f: &dyn Fn(&[f64]) -> f64) {
    let h = 1e-6;
    assert_eq!(x.len(), analytic.len(), "{name}: gradient length");
    let mut worst: f64 = 0.0;
    for i in 0..x.len() {
        let mut xp = x.to_vec();
        xp[i] += h;
        let mut xm = x.to_vec();
        xm[i] -= h;
        let numeric = (f(&xp) - f(&xm)) / (2.0 * h);
        let err = (numeric - analytic[i]).abs() / (1.0 + numeric.abs());
        worst = worst.max(err);
        assert!(
            err < 1e-6,
            "{name}[{i}]: numeric {numeric} vs analytic {}",
            analytic[i]
        );
    }
    assert!(worst.is_finite());
    eprintln!("{name}: worst relative error {worst:e}");
}

#[test]
fn mesh_conv_gradients() {
    let device = f64_device();
    let ad = device.clone().autodiff();
    let mut rng = Rng::new(20);
    let (edges, c, co) = (9, 2, 3);
    let stencil = random_stencil(&mut rng, edges);
    let x = rng.normals(edges * c);
    let w = rng.normals(7 * c * co);
    let b = rng.normals(co);
    let r = rng.normals(edges * co);

    let loss =
        |x: &[f64], w: &[f64], b: &[f64], dev: &Device| -> (Tensor<1>, MeshConv, Tensor<2>) {
            let st = StencilBatch::new(&[&stencil], dev).expect("valid");
            let conv = MeshConv {
                weight: Param::from_tensor(t2(w, 7 * c, co, dev)),
                bias: Some(Param::from_tensor(Tensor::from_data(
                    TensorData::new(b.to_vec(), [co]),
                    dev,
                ))),
            };
            let xt = t2(x, edges, c, dev);
            let xt = if dev.is_autodiff() {
                xt.require_grad()
            } else {
                xt
            };
            let y = conv.forward(xt.clone(), &st);
            ((y * t2(&r, edges, co, dev)).sum(), conv, xt)
        };
    let (l, conv, xt) = loss(&x, &w, &b, &ad);
    let grads = l.backward();
    let gx = values(xt.grad(&grads).expect("x grad"));
    let gw = values(conv.weight.grad(&grads).expect("w grad"));
    let gb = values(
        conv.bias
            .as_ref()
            .expect("bias")
            .grad(&grads)
            .expect("b grad"),
    );
    let scalar = |t: Tensor<1>| values(t)[0];
    check("x", &x, &gx, &|v| scalar(loss(v, &w, &b, &device).0));
    check("weight", &w, &gw, &|v| scalar(loss(&x, v, &b, &device).0));
    check("bias", &b, &gb, &|v| scalar(loss(&x, &w, v, &device).0));
}

#[test]
fn group_mean_gradients() {
    let device = f64_device();
    let ad = device.clone().autodiff();
    let mut rng = Rng::new(21);
    let groups_a: Vec<u32> = vec![0, 1, 0, 2, 2, 2, 1];
    let groups_b: Vec<u32> = vec![1, 0, 0];
    let (n_in, n_out, c) = (10, 5, 3);
    let x = rng.normals(n_in * c);
    let r = rng.normals(n_out * c);
    let loss = |x: &[f64], dev: &Device| -> (Tensor<1>, Tensor<2>) {
        let plan = PoolPlan::new(&[&groups_a, &groups_b], &[3, 2], dev).expect("partition");
        let xt = t2(x, n_in, c, dev);
        let xt = if dev.is_autodiff() {
            xt.require_grad()
        } else {
            xt
        };
        // Pool, then unpool and pool again: exercises both directions.
        let y = plan.mean(xt.clone());
        let y = y.clone() + plan.mean(plan.unpool(y) * 0.5);
        ((y * t2(&r, n_out, c, dev)).sum(), xt)
    };
    let (l, xt) = loss(&x, &ad);
    let g = values(xt.grad(&l.backward()).expect("x grad"));
    check("x", &x, &g, &|v| values(loss(v, &device).0)[0]);
}

#[test]
fn mesh_group_norm_gradients() {
    let device = f64_device();
    let ad = device.clone().autodiff();
    let mut rng = Rng::new(22);
    let counts = [5usize, 3];
    let (n, c) = (8, 4);
    let x = rng.normals(n * c);
    let r = rng.normals(n * c);
    let loss = |x: &[f64], dev: &Device| -> (Tensor<1>, Tensor<2>) {
        let seg = RowSegments::from_counts(&counts, dev);
        let norm = MeshGroupNormConfig::new(2, c).init(dev).expect("divisible");
        let xt = t2(x, n, c, dev);
        let xt = if dev.is_autodiff() {
            xt.require_grad()
        } else {
            xt
        };
        (
            (norm.forward(xt.clone(), &seg) * t2(&r, n, c, dev)).sum(),
            xt,
        )
    };
    let (l, xt) = loss(&x, &ad);
    let g = values(xt.grad(&l.backward()).expect("x grad"));
    check("x", &x, &g, &|v| values(loss(v, &device).0)[0]);
}

//! Shared helpers of the integration tests: device, RNG, random stencils, a toy provider.
#![allow(dead_code)]

use burn::prelude::*;
use quadmesh_nn::{BoxError, PoolPlanPart, PoolTopology, STENCIL_WIDTH};

/// The CPU device picked by cargo feature (flex by default, ndarray with `--features ndarray`).
pub fn test_device() -> Device {
    quadmesh_nn::cpu_device()
}

/// SplitMix64: a small deterministic generator, enough for test data.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    pub fn normals(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.normal()).collect()
    }
}

/// A random stencil of `edges` edges: neighbours never the edge itself; about one edge in
/// five is a boundary edge with `(d, f, g) = -1`.
pub fn random_stencil(rng: &mut Rng, edges: usize) -> Vec<i32> {
    assert!(edges >= 2);
    let mut s = Vec::with_capacity(edges * STENCIL_WIDTH);
    for e in 0..edges {
        let boundary = rng.below(5) == 0;
        for k in 0..STENCIL_WIDTH {
            if boundary && k >= 3 {
                s.push(-1);
            } else {
                let mut n = rng.below(edges - 1);
                if n >= e {
                    n += 1;
                }
                s.push(n as i32);
            }
        }
    }
    s
}

/// `[rows, cols]` tensor from f64 values (converted to the device's float type).
pub fn tensor2(values: Vec<f64>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

/// Reads a tensor back as f64 values.
pub fn values<const D: usize>(t: Tensor<D>) -> Vec<f64> {
    t.into_data().iter::<f64>().collect()
}

/// Toy pooling provider: pairs each edge with an unpaired neighbour, in increasing priority
/// (or edge order), until the target is reached; the pooled stencil maps the first member's
/// neighbours through the partition (self references become -1).
pub struct PairMerge {
    /// Current stencil of each mesh.
    pub stencils: Vec<Vec<i32>>,
    /// Order candidates by priority (true) or by edge index (false).
    pub use_priorities: bool,
    /// Priorities seen, per (layer, mesh).
    pub seen: Vec<(usize, usize, Vec<f32>)>,
}

impl PairMerge {
    pub fn new(stencils: Vec<Vec<i32>>, use_priorities: bool) -> Self {
        Self {
            stencils,
            use_priorities,
            seen: Vec::new(),
        }
    }
}

impl PoolTopology for PairMerge {
    fn pool(
        &mut self,
        mesh: usize,
        layer: usize,
        target: usize,
        priorities: &[f32],
    ) -> Result<PoolPlanPart, BoxError> {
        let stencil = self.stencils.get(mesh).ok_or("no such mesh")?;
        let edges = stencil.len() / STENCIL_WIDTH;
        if priorities.len() != edges {
            return Err("priorities do not match the mesh".into());
        }
        self.seen.push((layer, mesh, priorities.to_vec()));
        let mut order: Vec<usize> = (0..edges).collect();
        if self.use_priorities {
            order.sort_by(|&a, &b| priorities[a].total_cmp(&priorities[b]).then(a.cmp(&b)));
        }
        let mut partner: Vec<Option<usize>> = vec![None; edges];
        let mut paired = vec![false; edges];
        let mut live = edges;
        for &e in &order {
            if live <= target {
                break;
            }
            if paired[e] {
                continue;
            }
            let candidate = stencil[e * STENCIL_WIDTH..(e + 1) * STENCIL_WIDTH]
                .iter()
                .filter(|&&n| n >= 0)
                .map(|&n| n as usize)
                .find(|&n| n != e && !paired[n]);
            if let Some(n) = candidate {
                paired[e] = true;
                paired[n] = true;
                partner[e] = Some(n);
                partner[n] = Some(e);
                live -= 1;
            }
        }
        let mut group_of = vec![u32::MAX; edges];
        let mut first = Vec::new();
        for e in 0..edges {
            if group_of[e] == u32::MAX {
                let g = first.len() as u32;
                group_of[e] = g;
                if let Some(n) = partner[e] {
                    group_of[n] = g;
                }
                first.push(e);
            }
        }
        let mut new = Vec::with_capacity(first.len() * STENCIL_WIDTH);
        for (g, &e) in first.iter().enumerate() {
            for k in 0..STENCIL_WIDTH {
                let n = stencil[e * STENCIL_WIDTH + k];
                let mapped = if n < 0 {
                    -1
                } else {
                    group_of[n as usize] as i32
                };
                new.push(if mapped == g as i32 { -1 } else { mapped });
            }
        }
        self.stencils[mesh] = new.clone();
        Ok(PoolPlanPart {
            stencil: new,
            group_of,
        })
    }
}

/// Stencil of an `nu x nv` quad torus (closed, every edge has six neighbours): horizontal
/// edge `H(i, j) = j nu + i` from `v(i, j)` to `v(i + 1, j)`, vertical `V(i, j) = nu nv +
/// j nu + i` from `v(i, j)` to `v(i, j + 1)`; face `F(i, j)` is counter-clockwise
/// `H(i, j), V(i + 1, j), -H(i, j + 1), -V(i, j)`.
pub fn torus_stencil(nu: usize, nv: usize) -> Vec<i32> {
    let h = |i: usize, j: usize| ((j % nv) * nu + i % nu) as i32;
    let v = |i: usize, j: usize| (nu * nv + (j % nv) * nu + i % nu) as i32;
    let mut s = vec![0; 2 * nu * nv * STENCIL_WIDTH];
    for j in 0..nv {
        for i in 0..nu {
            let (ip, jp, im, jm) = (i + 1, j + 1, i + nu - 1, j + nv - 1);
            let e = h(i, j) as usize;
            s[e * 6..e * 6 + 6].copy_from_slice(&[
                v(ip, j),
                h(i, jp),
                v(i, j),
                v(i, jm),
                h(i, jm),
                v(ip, jm),
            ]);
            let e = v(i, j) as usize;
            s[e * 6..e * 6 + 6].copy_from_slice(&[
                h(im, jp),
                v(im, j),
                h(im, j),
                h(i, j),
                v(ip, j),
                h(i, jp),
            ]);
        }
    }
    s
}

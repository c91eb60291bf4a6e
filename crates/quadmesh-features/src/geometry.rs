//! The 7 geometric features of one edge, from the six points around it.
//!
//! Everything here is a pure function of point coordinates in `f64`; the
//! result is rounded to `f32` once, at the end. See the crate documentation
//! for the definitions and the degenerate-case values.

use glam::DVec3;

use crate::{DEGENERATE_ANGLE, DEGENERATE_DIHEDRAL, DEGENERATE_RATIO, RATIO_MAX};

/// The points around an edge, named as in the crate documentation.
///
/// `p0 = head(h)`, `p1 = tail(h)`, `p2 = head(next(h))`, `p3 = tail(prev(h))`
/// span face A; `p4 = head(next(t))`, `p5 = tail(prev(t))` span face B
/// (`t = twin(h)`), absent for a boundary edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct EdgePoints {
    pub p0: DVec3,
    pub p1: DVec3,
    pub p2: DVec3,
    pub p3: DVec3,
    /// `(p4, p5)`, or `None` on the boundary.
    pub b: Option<(DVec3, DVec3)>,
}

/// Angle between `u` and `v` in `[0, pi]`, robust for nearly parallel
/// vectors and independent of their lengths; `None` if either is zero.
#[inline(always)]
pub(crate) fn angle(u: DVec3, v: DVec3) -> Option<f64> {
    if u == DVec3::ZERO || v == DVec3::ZERO {
        return None;
    }
    let a = atan2_upper(u.cross(v).length(), u.dot(v));
    a.is_finite().then_some(a)
}

/// Cephes `atan` rational approximation on `[-0.2, 0.66]`, numerator.
const ATAN_P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136_2e2,
    -6.485_021_904_942_025e1,
];
/// Denominator (leading coefficient 1).
const ATAN_Q: [f64; 5] = [
    2.485_846_490_142_306_4e1,
    1.650_270_098_316_988_6e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];

/// `y.atan2(x)` for `y >= 0` (the upper half plane, result in `[0, pi]`),
/// within a few ulp of the libm call (tested) at one division fewer after
/// the argument reduction and inlinable, so that the corners of a face
/// overlap. NaN if both are zero or either is not finite.
#[inline(always)]
pub(crate) fn atan2_upper(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let ax = x.abs();
    let steep = y > ax;
    let (num, den) = if steep { (ax, y) } else { (y, ax) };
    // atan(num / den) with num / den in [0, 1]; above 0.66 use
    // atan(a) = pi/4 + atan((a - 1) / (a + 1)).
    let (base, t) = if num > 0.66 * den {
        (FRAC_PI_4, (num - den) / (num + den))
    } else {
        (0.0, num / den)
    };
    let z = t * t;
    let [p0, p1, p2, p3, p4] = ATAN_P;
    let [q0, q1, q2, q3, q4] = ATAN_Q;
    let p = (((p0 * z + p1) * z + p2) * z + p3) * z + p4;
    let q = ((((z + q0) * z + q1) * z + q2) * z + q3) * z + q4;
    let mut r = base + (t + t * (z * p / q));
    if steep {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    r
}

/// Inner angle at corner `c` between the directions to `a` and `b`
/// ([`DEGENERATE_ANGLE`] if a side has zero length).
#[inline(always)]
pub(crate) fn corner(c: DVec3, a: DVec3, b: DVec3) -> f64 {
    angle(a - c, b - c).unwrap_or(DEGENERATE_ANGLE)
}

/// Twice the vector area of the quad `a -> b -> c -> d`: the cross product
/// of its diagonals. Bit for bit the same for every starting corner.
#[inline]
pub(crate) fn quad_normal(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> DVec3 {
    (c - a).cross(d - b)
}

/// Dihedral `pi - angle(na, nb)` ([`DEGENERATE_DIHEDRAL`] for a zero normal).
#[inline]
pub(crate) fn dihedral(na: DVec3, nb: DVec3) -> f64 {
    match angle(na, nb) {
        Some(between) => std::f64::consts::PI - between,
        None => DEGENERATE_DIHEDRAL,
    }
}

/// `l1 / l2`, clamped to `[1 / RATIO_MAX, RATIO_MAX]`;
/// [`DEGENERATE_RATIO`] if a length is zero (or not a number).
#[inline]
pub(crate) fn ratio(l1: f64, l2: f64) -> f64 {
    let r = l1 / l2;
    if l1 == 0.0 || l2 == 0.0 || r.is_nan() {
        DEGENERATE_RATIO
    } else {
        r.clamp(1.0 / RATIO_MAX, RATIO_MAX)
    }
}

/// Sort four values ascending (a five-comparator network).
#[inline]
fn sort4(mut v: [f64; 4]) -> [f64; 4] {
    #[inline]
    fn cs(v: &mut [f64; 4], i: usize, j: usize) {
        if v[j] < v[i] {
            v.swap(i, j);
        }
    }
    cs(&mut v, 0, 1);
    cs(&mut v, 2, 3);
    cs(&mut v, 0, 2);
    cs(&mut v, 1, 3);
    cs(&mut v, 1, 2);
    v
}

/// The row `[dihedral, 4 angles ascending, 2 ratios ascending]` from its
/// unsorted parts.
#[inline]
pub(crate) fn assemble(dihedral: f64, angles: [f64; 4], ratios: [f64; 2]) -> [f32; 7] {
    let angles = sort4(angles);
    let (r0, r1) = if ratios[1] < ratios[0] {
        (ratios[1], ratios[0])
    } else {
        (ratios[0], ratios[1])
    };
    [
        dihedral as f32,
        angles[0] as f32,
        angles[1] as f32,
        angles[2] as f32,
        angles[3] as f32,
        r0 as f32,
        r1 as f32,
    ]
}

/// The boundary row: face B is the mirror image of face A across e.
#[inline]
pub(crate) fn assemble_boundary(a_angles: [f64; 2], ra: f64) -> [f32; 7] {
    assemble(
        DEGENERATE_DIHEDRAL,
        [a_angles[0], a_angles[1], a_angles[0], a_angles[1]],
        [ra, ra],
    )
}

/// The feature row computed directly from the six points.
#[inline]
pub(crate) fn features(p: &EdgePoints) -> [f32; 7] {
    let EdgePoints { p0, p1, p2, p3, b } = *p;
    // Face A runs p1 -> p0 -> p2 -> p3.
    let a_angles = [corner(p2, p0, p3), corner(p3, p2, p1)];
    let ra = ratio((p0 - p3).length(), (p1 - p2).length());
    match b {
        Some((p4, p5)) => {
            // Face B runs p0 -> p1 -> p4 -> p5.
            let na = quad_normal(p1, p0, p2, p3);
            let nb = quad_normal(p0, p1, p4, p5);
            let angles = [
                a_angles[0],
                a_angles[1],
                corner(p4, p1, p5),
                corner(p5, p4, p0),
            ];
            let rb = ratio((p1 - p5).length(), (p0 - p4).length());
            assemble(dihedral(na, nb), angles, [ra, rb])
        }
        None => assemble_boundary(a_angles, ra),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn pts(p: [[f64; 3]; 6], boundary: bool) -> EdgePoints {
        let v = p.map(DVec3::from_array);
        EdgePoints {
            p0: v[0],
            p1: v[1],
            p2: v[2],
            p3: v[3],
            b: (!boundary).then_some((v[4], v[5])),
        }
    }

    /// One data-driven case: points and the expected row.
    fn check(p: EdgePoints, expected: [f64; 7]) {
        let got = features(&p);
        for (k, (&g, &e)) in got.iter().zip(&expected).enumerate() {
            assert!(
                (f64::from(g) - e).abs() <= 1e-6 * e.abs().max(1.0),
                "channel {k}: got {g}, expected {e} (row {got:?})"
            );
        }
    }

    // p3 --- p2
    //  | A    |
    // p1 ==> p0      h runs p1 -> p0, face A above, face B below
    //  | B    |
    // p4 --- p5
    const FLAT: [[f64; 3]; 6] = [
        [1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
    ];

    #[test]
    fn flat_square_pair() {
        check(
            pts(FLAT, false),
            [PI, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 1.0, 1.0],
        );
    }

    #[test]
    fn folded_square_pair() {
        // Face B folded down to z = -1: a cube edge.
        let mut p = FLAT;
        p[4] = [0.0, 0.0, -1.0];
        p[5] = [1.0, 0.0, -1.0];
        check(
            pts(p, false),
            [
                FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 1.0, 1.0,
            ],
        );
    }

    #[test]
    fn boundary_mirrors_face_a() {
        let mut p = FLAT;
        p[2] = [2.0, 1.0, 0.0]; // parallelogram-ish trapezoid
        let e = features(&pts(p, true));
        assert_eq!(e[0], PI as f32);
        assert_eq!(e[1], e[2]);
        assert_eq!(e[3], e[4]);
        assert_eq!(e[5], e[6]);
    }

    #[test]
    fn degenerate_points_are_finite() {
        let z = [0.0; 3];
        check(
            pts([z; 6], false),
            [
                DEGENERATE_DIHEDRAL,
                DEGENERATE_ANGLE,
                DEGENERATE_ANGLE,
                DEGENERATE_ANGLE,
                DEGENERATE_ANGLE,
                DEGENERATE_RATIO,
                DEGENERATE_RATIO,
            ],
        );
        // Zero-area but non-degenerate corners: all points on a line.
        let line = [
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-2.0, 0.0, 0.0],
        ];
        let row = features(&pts(line, false));
        assert!(row.iter().all(|x| x.is_finite()), "{row:?}");
        assert_eq!(row[0], DEGENERATE_DIHEDRAL as f32);
        // One diagonal of zero length, the other not: ratio reads as 1.
        let mut p = FLAT;
        p[3] = p[0];
        let row = features(&pts(p, false));
        assert!(row.iter().all(|x| x.is_finite()), "{row:?}");
        // Huge coordinates overflow to infinity in products: still finite.
        let big = FLAT.map(|q| q.map(|c| c * 1e300 + 1e300));
        let row = features(&pts(big, false));
        assert!(row.iter().all(|x| x.is_finite()), "{row:?}");
    }

    #[test]
    fn extreme_ratio_is_clamped() {
        let mut p = FLAT;
        p[2] = [1e-9, 1e-12, 0.0]; // p2 almost on p1: diagonal p1-p2 ~ 0
        let row = features(&pts(p, false));
        assert_eq!(row[6], RATIO_MAX as f32);
    }

    #[test]
    fn atan2_upper_matches_libm() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut worst = 0f64;
        for i in 0..200_000u32 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            let th = match i % 4 {
                0 => u * 1e-7,
                1 => PI - u * 1e-7,
                2 => FRAC_PI_2 + (u - 0.5) * 1e-6,
                _ => u * PI,
            };
            let r = 10f64.powi(i as i32 % 13 - 6);
            let (y, x) = (th.sin() * r, th.cos() * r);
            let want = y.atan2(x);
            worst = worst.max((atan2_upper(y, x) - want).abs() / want.max(f64::MIN_POSITIVE));
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        assert_eq!(atan2_upper(0.0, 1.0), 0.0);
        assert_eq!(atan2_upper(0.0, -1.0), PI);
        assert_eq!(atan2_upper(1.0, 0.0), FRAC_PI_2);
        assert!(atan2_upper(0.0, 0.0).is_nan());
    }

    #[test]
    fn sort4_sorts_every_permutation() {
        let base = [1.0, 2.0, 3.0, 4.0];
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    for d in 0..4 {
                        let idx = [a, b, c, d];
                        let mut seen = [false; 4];
                        idx.iter().for_each(|&i| seen[i] = true);
                        if seen.iter().all(|&s| s) {
                            assert_eq!(sort4(idx.map(|i| base[i])), base);
                        }
                    }
                }
            }
        }
    }
}

//! The implicit creature: a smooth union of part-tagged primitives.
//!
//! A [`Field`] is a signed function `F(p)` that is negative inside the
//! creature and positive outside. It is built from [`Primitive`]s (tapered
//! capsules and oriented ellipsoids), each tagged with the [`Part`] it belongs
//! to, combined with the polynomial smooth minimum
//!
//! ```text
//! smin(a, b, k) = mix(b, a, h) - k h (1 - h),  h = clamp(0.5 + 0.5 (b - a) / k, 0, 1)
//! ```
//!
//! folded over the primitives in order (so evaluation is deterministic).
//! Dents are subtracted with the matching smooth maximum, and a few
//! low-amplitude sine waves add a sculpt-like undulation.
//!
//! The part that owns a point is the part of the primitive with the smallest
//! distance there ([`Field::part_at`]); dents and the undulation never own a
//! point.

use glam::{DMat3, DVec3};

use crate::parts::Part;

/// One solid shape of the creature.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A segment from `a` to `b` swept by a sphere whose radius varies
    /// linearly from `ra` (at `a`) to `rb` (at `b`).
    Capsule {
        /// First end.
        a: DVec3,
        /// Second end.
        b: DVec3,
        /// Radius at `a`.
        ra: f64,
        /// Radius at `b`.
        rb: f64,
    },
    /// An ellipsoid with semi-axes `radii` along the columns of `frame`.
    Ellipsoid {
        /// Centre.
        center: DVec3,
        /// Orthonormal frame; its columns are the ellipsoid's axes.
        frame: DMat3,
        /// Semi-axis lengths along the frame's columns.
        radii: DVec3,
    },
}

impl Shape {
    /// Approximate signed distance from `p` (negative inside).
    pub fn distance(&self, p: DVec3) -> f64 {
        match *self {
            Shape::Capsule { a, b, ra, rb } => {
                let ab = b - a;
                let len2 = ab.length_squared();
                let t = if len2 > 0.0 {
                    ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p - (a + ab * t)).length() - (ra + (rb - ra) * t)
            }
            Shape::Ellipsoid {
                center,
                frame,
                radii,
            } => {
                // Local coordinates: frame is orthonormal, so its transpose inverts it.
                let q = frame.transpose() * (p - center);
                let k0 = (q / radii).length();
                let k1 = (q / (radii * radii)).length();
                if k1 > 0.0 {
                    k0 * (k0 - 1.0) / k1
                } else {
                    -radii.min_element()
                }
            }
        }
    }

    /// A conservative axis-aligned box around the shape.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        match *self {
            Shape::Capsule { a, b, ra, rb } => {
                let r = DVec3::splat(ra.max(rb));
                (a.min(b) - r, a.max(b) + r)
            }
            Shape::Ellipsoid { center, radii, .. } => {
                let r = DVec3::splat(radii.max_element());
                (center - r, center + r)
            }
        }
    }

    /// The smallest radius of the shape (its thinnest cross-section).
    pub fn thickness(&self) -> f64 {
        match *self {
            Shape::Capsule { ra, rb, .. } => ra.min(rb),
            Shape::Ellipsoid { radii, .. } => radii.min_element(),
        }
    }
}

/// A shape, the part it belongs to, and how softly it blends in.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// The geometry.
    pub shape: Shape,
    /// The part it belongs to (for segmentation labels).
    pub part: Part,
    /// Smooth-union radius used when this primitive joins the shapes before it.
    pub blend: f64,
}

/// A small sphere carved out of the surface with a smooth maximum.
#[derive(Clone, Debug, PartialEq)]
pub struct Dent {
    /// Centre of the carved sphere.
    pub center: DVec3,
    /// Its radius.
    pub radius: f64,
    /// Smooth-subtraction radius.
    pub blend: f64,
}

/// A sine wave `amplitude * sin(direction . p + phase)` added to the field.
#[derive(Clone, Debug, PartialEq)]
pub struct Wave {
    /// Wave vector (direction times angular frequency).
    pub direction: DVec3,
    /// Phase in radians.
    pub phase: f64,
    /// Amplitude (in field units, i.e. distance).
    pub amplitude: f64,
}

/// The implicit surface of one creature. See the module docs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Field {
    /// Solid primitives, in union order (must not be empty to be useful).
    pub primitives: Vec<Primitive>,
    /// Dents subtracted after the union.
    pub dents: Vec<Dent>,
    /// Undulation waves added last.
    pub waves: Vec<Wave>,
}

/// Polynomial smooth minimum of `a` and `b` with radius `k`.
pub fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h - k * h * (1.0 - h)
}

/// Polynomial smooth maximum of `a` and `b` with radius `k`.
pub fn smooth_max(a: f64, b: f64, k: f64) -> f64 {
    -smooth_min(-a, -b, k)
}

impl Field {
    /// Add a primitive.
    pub fn push(&mut self, shape: Shape, part: Part, blend: f64) {
        self.primitives.push(Primitive { shape, part, blend });
    }

    /// The field value at `p` (negative inside). An empty field is +infinity.
    pub fn value(&self, p: DVec3) -> f64 {
        let mut it = self.primitives.iter();
        let Some(first) = it.next() else {
            return f64::INFINITY;
        };
        let mut d = first.shape.distance(p);
        for prim in it {
            d = smooth_min(d, prim.shape.distance(p), prim.blend);
        }
        for dent in &self.dents {
            let s = (p - dent.center).length() - dent.radius;
            d = smooth_max(d, -s, dent.blend);
        }
        for w in &self.waves {
            d += w.amplitude * (w.direction.dot(p) + w.phase).sin();
        }
        d
    }

    /// Central-difference gradient of [`Field::value`] with step `eps`.
    pub fn gradient(&self, p: DVec3, eps: f64) -> DVec3 {
        let dx = DVec3::new(eps, 0.0, 0.0);
        let dy = DVec3::new(0.0, eps, 0.0);
        let dz = DVec3::new(0.0, 0.0, eps);
        DVec3::new(
            self.value(p + dx) - self.value(p - dx),
            self.value(p + dy) - self.value(p - dy),
            self.value(p + dz) - self.value(p - dz),
        ) / (2.0 * eps)
    }

    /// The part owning `p`: that of the primitive nearest to `p` (smallest
    /// signed distance; the first one wins ties). `None` for an empty field.
    pub fn part_at(&self, p: DVec3) -> Option<Part> {
        let mut best: Option<(f64, Part)> = None;
        for prim in &self.primitives {
            let d = prim.shape.distance(p);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, prim.part));
            }
        }
        best.map(|(_, part)| part)
    }

    /// A conservative bounding box of the surface (`None` for an empty field).
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let mut it = self.primitives.iter().map(|p| p.shape.bounds());
        let first = it.next()?;
        let (lo, hi) = it.fold(first, |(lo, hi), (a, b)| (lo.min(a), hi.max(b)));
        let wave: f64 = self.waves.iter().map(|w| w.amplitude.abs()).sum();
        let blend = self
            .primitives
            .iter()
            .map(|p| p.blend)
            .fold(0.0f64, f64::max);
        // smin can grow the solid by at most k/4; waves by their amplitudes.
        let m = DVec3::splat(wave + 0.25 * blend);
        Some((lo - m, hi + m))
    }

    /// The thinnest primitive's thickness (`None` for an empty field).
    pub fn min_thickness(&self) -> Option<f64> {
        self.primitives
            .iter()
            .map(|p| p.shape.thickness())
            .reduce(f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_distance(shape: Shape, cases: &[(DVec3, f64)]) {
        for &(p, want) in cases {
            let got = shape.distance(p);
            assert!(
                (got - want).abs() < 1e-9,
                "{shape:?} at {p}: {got} != {want}"
            );
        }
    }

    #[test]
    fn capsule_distances() {
        let c = Shape::Capsule {
            a: DVec3::ZERO,
            b: DVec3::X * 2.0,
            ra: 0.5,
            rb: 0.5,
        };
        check_distance(
            c,
            &[
                (DVec3::new(1.0, 0.0, 0.0), -0.5),
                (DVec3::new(1.0, 1.0, 0.0), 0.5),
                (DVec3::new(-1.0, 0.0, 0.0), 0.5),
                (DVec3::new(3.0, 0.0, 0.0), 0.5),
            ],
        );
    }

    #[test]
    fn sphere_as_ellipsoid() {
        let e = Shape::Ellipsoid {
            center: DVec3::ONE,
            frame: DMat3::IDENTITY,
            radii: DVec3::splat(2.0),
        };
        check_distance(
            e,
            &[
                (DVec3::ONE + DVec3::X * 3.0, 1.0),
                (DVec3::ONE + DVec3::Y, -1.0),
            ],
        );
    }

    #[test]
    fn smooth_min_is_below_min_and_close_far_away() {
        for &(a, b) in &[(0.0, 0.0), (1.0, -1.0), (0.3, 0.2), (5.0, -5.0)] {
            let s = smooth_min(a, b, 0.5);
            assert!(s <= a.min(b) + 1e-15);
            assert!(s >= a.min(b) - 0.125 - 1e-15);
        }
        assert_eq!(smooth_min(5.0, -5.0, 0.5), -5.0);
        assert_eq!(smooth_min(1.0, 2.0, 0.0), 1.0);
    }

    #[test]
    fn part_at_picks_nearest_primitive() {
        let mut f = Field::default();
        f.push(
            Shape::Capsule {
                a: DVec3::ZERO,
                b: DVec3::X,
                ra: 0.3,
                rb: 0.3,
            },
            Part::Body,
            0.1,
        );
        f.push(
            Shape::Capsule {
                a: DVec3::X * 3.0,
                b: DVec3::X * 4.0,
                ra: 0.3,
                rb: 0.3,
            },
            Part::Head,
            0.1,
        );
        assert_eq!(f.part_at(DVec3::new(0.5, 0.3, 0.0)), Some(Part::Body));
        assert_eq!(f.part_at(DVec3::new(3.5, 0.3, 0.0)), Some(Part::Head));
        assert_eq!(Field::default().part_at(DVec3::ZERO), None);
        assert!(f.value(DVec3::new(0.5, 0.0, 0.0)) < 0.0);
        assert!(f.value(DVec3::new(2.0, 0.0, 0.0)) > 0.0);
    }
}

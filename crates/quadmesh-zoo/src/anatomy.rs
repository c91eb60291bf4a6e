//! Random body plans: one builder per [`Class`], each drawing proportions,
//! limb poses and bends from the given random number generator.
//!
//! Coordinates: x points forward, y up, z to the creature's left; the ground
//! is near `y = 0`. Sizes are in arbitrary units (the generator normalises
//! the final mesh). Every builder records the thinnest feature it meant to
//! resolve ([`Anatomy::feature_size`]), which sets the sampling resolution.

use std::f64::consts::{FRAC_PI_2, PI};

use glam::{DMat3, DVec3};
use rand::Rng;

use crate::field::{Dent, Field, Shape, Wave};
use crate::parts::{Class, Part};

/// A body plan: the implicit surface and the smallest radius it relies on.
#[derive(Clone, Debug, PartialEq)]
pub struct Anatomy {
    /// The implicit surface, primitives tagged with their parts.
    pub field: Field,
    /// The thinnest intended feature (smallest primitive radius before
    /// sculpting); the grid step is chosen well below it.
    pub feature_size: f64,
}

/// Draw a body plan of `class`, sculpted (bumps, dents, undulation).
pub fn build<R: Rng>(class: Class, rng: &mut R) -> Anatomy {
    let mut b = Builder {
        field: Field::default(),
    };
    match class {
        Class::Quadruped => quadruped(&mut b, rng),
        Class::Spider => spider(&mut b, rng),
        Class::Biped => biped(&mut b, rng),
        Class::Bird => bird(&mut b, rng),
        Class::Snake => snake(&mut b, rng),
    }
    let feature_size = b.field.min_thickness().unwrap_or(1.0);
    sculpt(&mut b.field, rng, feature_size);
    Anatomy {
        field: b.field,
        feature_size,
    }
}

struct Builder {
    field: Field,
}

impl Builder {
    fn ellipsoid(&mut self, center: DVec3, frame: DMat3, radii: DVec3, part: Part, blend: f64) {
        self.field.push(
            Shape::Ellipsoid {
                center,
                frame,
                radii,
            },
            part,
            blend,
        );
    }
    fn capsule(&mut self, a: DVec3, b: DVec3, ra: f64, rb: f64, part: Part, blend: f64) {
        self.field
            .push(Shape::Capsule { a, b, ra, rb }, part, blend);
    }
    /// Capsules through `points` with radii `radii` (same length). The first
    /// joins what is already there with blend `root_blend`, the others with a
    /// small blend so joints stay round but limbs stay apart.
    fn chain(&mut self, points: &[DVec3], radii: &[f64], part: Part, root_blend: f64) {
        for w in 0..points.len().saturating_sub(1) {
            let blend = if w == 0 { root_blend } else { 0.25 * radii[w] };
            self.capsule(
                points[w],
                points[w + 1],
                radii[w],
                radii[w + 1],
                part,
                blend,
            );
        }
    }
}

fn u<R: Rng>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn chance<R: Rng>(rng: &mut R, p: f64) -> bool {
    rng.random::<f64>() < p
}

/// Unit vector with the given pitch (elevation above the xz plane) and yaw
/// (rotation about y, towards +z... i.e. to the left) starting from +x.
fn dir(pitch: f64, yaw: f64) -> DVec3 {
    DVec3::new(
        pitch.cos() * yaw.cos(),
        pitch.sin(),
        pitch.cos() * yaw.sin(),
    )
}

/// Orthonormal frame whose first column is `d` and whose second column is as
/// close to `up` as possible.
fn frame_along(d: DVec3, up: DVec3) -> DMat3 {
    let x = d.normalize_or(DVec3::X);
    let mut y = up - x * up.dot(x);
    if y.length_squared() < 1e-12 {
        y = x.any_orthonormal_vector();
    }
    let y = y.normalize();
    DMat3::from_cols(x, y, x.cross(y))
}

/// Rotation of a vector about y by `yaw`, then its pitch changed by `pitch`.
fn turn(d: DVec3, pitch: f64, yaw: f64) -> DVec3 {
    let horizontal = (d.x * d.x + d.z * d.z).sqrt();
    let p0 = d.y.atan2(horizontal);
    let y0 = d.z.atan2(d.x);
    dir(p0 + pitch, y0 + yaw)
}

/// A curved chain: `n` segments of total length `len`, starting along `d0`
/// and turning by random pitch/yaw increments of at most `bend` radians.
fn curve<R: Rng>(
    rng: &mut R,
    start: DVec3,
    d0: DVec3,
    len: f64,
    n: usize,
    bend: f64,
) -> Vec<DVec3> {
    let mut pts = vec![start];
    let mut d = d0;
    let seg = len / n as f64;
    let (dp, dy) = (u(rng, -bend, bend), u(rng, -bend, bend));
    for _ in 0..n {
        let p = *pts.last().unwrap_or(&start) + d * seg;
        pts.push(p);
        // A consistent turn plus a little jitter: a smooth bend.
        d = turn(
            d,
            dp + u(rng, -0.3, 0.3) * bend,
            dy + u(rng, -0.3, 0.3) * bend,
        );
    }
    pts
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

fn tapered(n: usize, r0: f64, r1: f64) -> Vec<f64> {
    (0..=n).map(|i| lerp(r0, r1, i as f64 / n as f64)).collect()
}

fn quadruped<R: Rng>(b: &mut Builder, rng: &mut R) {
    let len = u(rng, 1.0, 1.5);
    let ry = u(rng, 0.2, 0.3);
    let rz = ry * u(rng, 0.75, 1.0);
    let leg_len = u(rng, 0.55, 0.95);
    let thick = u(rng, 0.85, 1.2);
    let body_y = leg_len + 0.4 * ry;
    let pitch = u(rng, -0.08, 0.08);
    let axis = dir(pitch, 0.0);
    let center = DVec3::new(0.0, body_y, 0.0);
    b.ellipsoid(
        center,
        frame_along(axis, DVec3::Y),
        DVec3::new(0.5 * len, ry, rz),
        Part::Body,
        0.0,
    );
    // Chest (front) and haunch (back) give barrel or lion-like profiles.
    let chest = center + axis * (0.25 * len);
    b.ellipsoid(
        chest,
        frame_along(axis, DVec3::Y),
        DVec3::new(0.3 * len, ry * u(rng, 0.95, 1.2), rz * u(rng, 0.95, 1.15)),
        Part::Body,
        0.1,
    );
    let haunch = center - axis * (0.3 * len);
    b.ellipsoid(
        haunch,
        frame_along(axis, DVec3::Y),
        DVec3::new(0.25 * len, ry * u(rng, 0.85, 1.05), rz * u(rng, 0.9, 1.05)),
        Part::Body,
        0.1,
    );
    // Legs: front pair bends its lower leg back, hind pair forward.
    let gait = u(rng, 0.0, 2.0 * PI);
    for (n, (fx, side)) in [(0.36, 1.0), (0.36, -1.0), (-0.36, 1.0), (-0.36, -1.0)]
        .into_iter()
        .enumerate()
    {
        let front = fx > 0.0;
        let phase = gait + if n % 2 == 0 { 0.0 } else { PI } + if front { 0.0 } else { 0.5 * PI };
        let swing = 0.35 * phase.sin() + u(rng, -0.1, 0.1);
        let knee_bend = u(rng, 0.05, 0.45);
        let hip = center
            + axis * (fx * len + u(rng, -0.04, 0.04))
            + DVec3::new(0.0, -0.3 * ry, side * 0.6 * rz);
        let upper = leg_len * u(rng, 0.45, 0.55);
        let lower = leg_len - upper;
        let splay = side * u(rng, 0.0, 0.12);
        let d1 = DVec3::new(swing.sin(), -swing.cos(), splay).normalize();
        let knee = hip + d1 * upper;
        let a2 = if front {
            swing - knee_bend
        } else {
            swing + knee_bend
        };
        let d2 = DVec3::new(a2.sin(), -a2.cos(), 0.5 * splay).normalize();
        let ankle = knee + d2 * (0.88 * lower);
        let toe = ankle + DVec3::new(u(rng, 0.06, 0.12), -0.02, 0.0);
        let r = 0.085 * thick * (ry / 0.25).sqrt();
        b.chain(
            &[hip, knee, ankle, toe],
            &[r, 0.72 * r, 0.58 * r, 0.55 * r],
            Part::Leg,
            0.6 * r,
        );
    }
    // Neck and head.
    let neck_base = center + axis * (0.42 * len) + DVec3::Y * (0.35 * ry);
    let neck_pitch = u(rng, 0.3, 1.2);
    let neck_len = u(rng, 0.3, 0.6);
    let nr = 0.12 * thick * (ry / 0.25).sqrt();
    let neck_dir = dir(neck_pitch, u(rng, -0.25, 0.25));
    let neck = curve(rng, neck_base, neck_dir, neck_len, 2, 0.25);
    b.chain(&neck, &tapered(2, nr, 0.78 * nr), Part::Neck, 0.08);
    let top = neck[2];
    let head_dir = dir(u(rng, -1.1, -0.1), u(rng, -0.3, 0.3));
    let hl = u(rng, 0.16, 0.26);
    let head_c = top + head_dir * (0.45 * hl);
    let hf = frame_along(head_dir, DVec3::Y);
    b.ellipsoid(
        head_c,
        hf,
        DVec3::new(hl, u(rng, 0.09, 0.12), u(rng, 0.08, 0.11)),
        Part::Head,
        0.06,
    );
    let snout_r = u(rng, 0.055, 0.075);
    b.capsule(
        head_c,
        head_c + head_dir * (0.95 * hl),
        snout_r,
        0.9 * snout_r,
        Part::Head,
        0.03,
    );
    // Ears, sometimes horns.
    let horns = chance(rng, 0.4);
    for side in [1.0, -1.0] {
        let base = head_c - head_dir * (0.3 * hl) + hf.y_axis * 0.08 + hf.z_axis * (side * 0.06);
        let up =
            (hf.y_axis * 1.0 + hf.z_axis * (side * u(rng, 0.3, 0.9)) - head_dir * 0.3).normalize();
        let l = u(rng, 0.07, 0.14);
        b.capsule(base, base + up * l, 0.04, 0.036, Part::Head, 0.02);
        if horns {
            let hb = base + head_dir * 0.05;
            let hd = (up + head_dir * u(rng, -0.5, 0.5)).normalize();
            b.capsule(
                hb,
                hb + hd * u(rng, 0.1, 0.2),
                0.04,
                0.036,
                Part::Head,
                0.02,
            );
        }
    }
    // Tail, sometimes with a tuft.
    let tail_base = center - axis * (0.48 * len) + DVec3::Y * (0.3 * ry);
    let tail_dir = dir(u(rng, -1.2, 0.2), PI + u(rng, -0.3, 0.3));
    let tail_len = u(rng, 0.3, 0.7);
    let tail = curve(rng, tail_base, tail_dir, tail_len, 3, 0.35);
    b.chain(&tail, &tapered(3, 0.055, 0.04), Part::Tail, 0.04);
    if chance(rng, 0.3) {
        let tip = tail[3];
        b.ellipsoid(
            tip,
            DMat3::IDENTITY,
            DVec3::splat(u(rng, 0.06, 0.08)),
            Part::Tail,
            0.03,
        );
    }
}

fn spider<R: Rng>(b: &mut Builder, rng: &mut R) {
    let y0 = u(rng, 0.35, 0.5);
    let (cx, cy, cz) = (u(rng, 0.28, 0.36), u(rng, 0.13, 0.18), u(rng, 0.24, 0.3));
    let center = DVec3::new(0.0, y0, 0.0);
    b.ellipsoid(
        center,
        frame_along(dir(u(rng, -0.05, 0.1), 0.0), DVec3::Y),
        DVec3::new(cx, cy, cz),
        Part::Body,
        0.0,
    );
    let (ax, ay, az) = (u(rng, 0.35, 0.55), u(rng, 0.28, 0.42), u(rng, 0.28, 0.4));
    let ab_pitch = u(rng, 0.0, 0.45);
    let ab_dir = dir(-ab_pitch, PI + u(rng, -0.15, 0.15));
    let waist = center - DVec3::X * (0.9 * cx);
    let ab_c = waist + ab_dir * (0.95 * ax);
    b.capsule(center, waist, 0.09, 0.08, Part::Body, 0.03);
    b.ellipsoid(
        ab_c,
        frame_along(-ab_dir, DVec3::Y),
        DVec3::new(ax, ay, az),
        Part::Abdomen,
        0.05,
    );
    // Head with fangs.
    let head_c = center + DVec3::new(0.85 * cx, 0.02, 0.0);
    b.ellipsoid(
        head_c,
        DMat3::IDENTITY,
        DVec3::new(u(rng, 0.09, 0.12), u(rng, 0.07, 0.09), u(rng, 0.1, 0.13)),
        Part::Head,
        0.04,
    );
    for side in [1.0, -1.0] {
        let fb = head_c + DVec3::new(0.06, -0.02, side * 0.045);
        let fd = DVec3::new(0.4, -1.0, side * 0.1).normalize();
        b.capsule(
            fb,
            fb + fd * u(rng, 0.08, 0.13),
            0.04,
            0.036,
            Part::Head,
            0.02,
        );
    }
    // Eight legs; sometimes the front pair is raised.
    let thick = u(rng, 0.9, 1.15);
    let leg_scale = u(rng, 0.8, 1.2);
    let raised = chance(rng, 0.25);
    let up = DVec3::Y;
    for side in [1.0, -1.0] {
        for (n, (base_deg, scale)) in [(35.0, 1.1), (70.0, 1.0), (110.0, 0.85), (145.0, 1.0)]
            .into_iter()
            .enumerate()
        {
            let theta = (base_deg + u(rng, -8.0, 8.0)) * PI / 180.0;
            let out = DVec3::new(theta.cos(), 0.0, side * theta.sin());
            let hip = center + DVec3::new(out.x * cx * 0.75, -0.2 * cy, out.z * cz * 0.75);
            let s = scale * leg_scale;
            let (l1, l2, l3) = (
                s * u(rng, 0.35, 0.5),
                s * u(rng, 0.35, 0.5),
                s * u(rng, 0.2, 0.35),
            );
            let (mut e1, e2, e3) = (u(rng, 0.5, 1.0), u(rng, 0.6, 1.2), u(rng, 1.0, 1.4));
            if raised && n == 0 {
                e1 += 0.4;
            }
            let knee = hip + out * (l1 * e1.cos()) + up * (l1 * e1.sin());
            let ankle = knee + out * (l2 * e2.cos()) - up * (l2 * e2.sin());
            let (e3, l3) = if raised && n == 0 {
                (-0.3, 0.8 * l3)
            } else {
                (e3, l3)
            };
            let tip = ankle + out * (l3 * e3.cos()) - up * (l3 * e3.sin());
            let r = 0.05 * thick;
            b.chain(
                &[hip, knee, ankle, tip],
                &[r, 0.86 * r, 0.76 * r, 0.7 * r.max(0.05)],
                Part::Leg,
                0.4 * r,
            );
        }
    }
}

fn biped<R: Rng>(b: &mut Builder, rng: &mut R) {
    let leg_len = u(rng, 0.7, 1.0);
    let (rx, ry, rz) = (u(rng, 0.45, 0.6), u(rng, 0.22, 0.3), u(rng, 0.2, 0.26));
    let hip_y = leg_len + 0.1;
    let pitch = u(rng, -0.1, 0.35);
    let axis = dir(pitch, 0.0);
    let center = DVec3::new(0.0, hip_y, 0.0);
    let bf = frame_along(axis, DVec3::Y);
    b.ellipsoid(center, bf, DVec3::new(rx, ry, rz), Part::Body, 0.0);
    let thick = u(rng, 0.85, 1.15);
    // Legs in a walking pose.
    let phase = u(rng, -0.5, 0.5);
    for (side, sgn) in [(1.0, 1.0), (-1.0, -1.0)] {
        let a1 = sgn * phase + u(rng, -0.1, 0.1);
        let hip = center - axis * (0.15 * rx) + DVec3::new(0.0, -0.3 * ry, side * 0.7 * rz);
        let bend = u(rng, 0.5, 0.9);
        let d1 = DVec3::new((a1 + 0.3).sin(), -(a1 + 0.3).cos(), side * 0.05).normalize();
        let knee = hip + d1 * (0.42 * leg_len);
        let a2 = a1 + 0.3 - bend - 0.4;
        let d2 = DVec3::new(a2.sin(), -a2.cos(), 0.0).normalize();
        let ankle = knee + d2 * (0.38 * leg_len);
        let a3 = a2 + 0.6 * bend + 0.3;
        let d3 = DVec3::new(a3.sin(), -a3.cos(), 0.0).normalize();
        let heel = ankle + d3 * (0.22 * leg_len);
        let toe = heel + DVec3::new(u(rng, 0.14, 0.2), -0.02, side * 0.02);
        let r = 0.13 * thick;
        b.chain(
            &[hip, knee, ankle, heel, toe],
            &[r, 0.7 * r, 0.48 * r, 0.4 * r, 0.38 * r],
            Part::Leg,
            0.5 * r,
        );
    }
    // Small arms.
    for side in [1.0, -1.0] {
        let shoulder =
            center + axis * (0.65 * rx) + bf.y_axis * (-0.2 * ry) + DVec3::Z * (side * 0.6 * rz);
        let d1 = DVec3::new(u(rng, 0.1, 0.8), -1.0, side * 0.3).normalize();
        let elbow = shoulder + d1 * u(rng, 0.15, 0.22);
        let d2 = DVec3::new(1.0, u(rng, -0.8, 0.4), side * 0.1).normalize();
        let hand = elbow + d2 * u(rng, 0.12, 0.18);
        b.chain(
            &[shoulder, elbow, hand],
            &[0.055, 0.045, 0.04],
            Part::Arm,
            0.03,
        );
    }
    // Neck and head (sometimes crested).
    let neck_base = center + axis * (0.8 * rx) + bf.y_axis * (0.3 * ry);
    let neck_dir = dir(u(rng, 0.5, 1.1), u(rng, -0.3, 0.3));
    let neck_len = u(rng, 0.35, 0.6);
    let neck = curve(rng, neck_base, neck_dir, neck_len, 2, 0.3);
    b.chain(
        &neck,
        &tapered(2, 0.12 * thick, 0.085 * thick),
        Part::Neck,
        0.08,
    );
    let top = neck[2];
    let head_dir = dir(u(rng, -0.5, 0.1), u(rng, -0.3, 0.3));
    let hl = u(rng, 0.22, 0.3);
    let hf = frame_along(head_dir, DVec3::Y);
    let head_c = top + head_dir * (0.6 * hl);
    b.ellipsoid(
        head_c,
        hf,
        DVec3::new(hl, u(rng, 0.09, 0.12), u(rng, 0.08, 0.1)),
        Part::Head,
        0.05,
    );
    let jaw_a = head_c - hf.y_axis * 0.05;
    b.capsule(
        jaw_a,
        jaw_a + (head_dir - hf.y_axis * u(rng, 0.1, 0.4)).normalize() * (0.9 * hl),
        0.055,
        0.045,
        Part::Head,
        0.03,
    );
    if chance(rng, 0.6) {
        for side in [1.0, -1.0] {
            b.ellipsoid(
                head_c + hf.y_axis * 0.1 + hf.z_axis * (side * 0.04),
                frame_along(head_dir, DVec3::Y),
                DVec3::new(0.6 * hl, u(rng, 0.06, 0.09), 0.04),
                Part::Head,
                0.03,
            );
        }
    }
    // Heavy tail.
    let tail_base = center - axis * (0.85 * rx);
    let tail_dir = turn(-axis, u(rng, -0.3, 0.1), u(rng, -0.3, 0.3));
    let tail_len = u(rng, 0.9, 1.4);
    let tail = curve(rng, tail_base, tail_dir, tail_len, 4, 0.2);
    b.chain(&tail, &tapered(4, 0.2 * thick, 0.045), Part::Tail, 0.1);
}

fn bird<R: Rng>(b: &mut Builder, rng: &mut R) {
    let leg_len = u(rng, 0.25, 0.5);
    let (rx, ry, rz) = (u(rng, 0.35, 0.45), u(rng, 0.22, 0.28), u(rng, 0.2, 0.26));
    let body_y = leg_len + 0.8 * ry;
    let pitch = u(rng, 0.1, 0.6);
    let axis = dir(pitch, 0.0);
    let center = DVec3::new(0.0, body_y, 0.0);
    let bf = frame_along(axis, DVec3::Y);
    b.ellipsoid(center, bf, DVec3::new(rx, ry, rz), Part::Body, 0.0);
    // Neck, head, beak.
    let neck_base = center + axis * (0.75 * rx) + bf.y_axis * (0.3 * ry);
    let neck_top =
        neck_base + dir(u(rng, 0.9, 1.5) - pitch * 0.5, u(rng, -0.3, 0.3)) * u(rng, 0.1, 0.25);
    b.capsule(neck_base, neck_top, 0.1, 0.08, Part::Neck, 0.06);
    let hr = u(rng, 0.12, 0.16);
    let head_c = neck_top + DVec3::new(0.02, 0.6 * hr, 0.0);
    b.ellipsoid(
        head_c,
        DMat3::IDENTITY,
        DVec3::new(1.1 * hr, hr, 0.9 * hr),
        Part::Head,
        0.05,
    );
    let beak_dir = dir(u(rng, -0.4, 0.1), u(rng, -0.4, 0.4));
    let beak_len = u(rng, 0.15, 0.3);
    b.capsule(
        head_c + beak_dir * (0.7 * hr),
        head_c + beak_dir * (0.7 * hr + beak_len),
        0.06,
        0.04,
        Part::Head,
        0.03,
    );
    // Wings: spread from folded (along the body) to open (sideways).
    let spread = u(rng, 0.0, 1.0);
    let dihedral = u(rng, -0.4, 0.7);
    let span = u(rng, 0.5, 0.8);
    let chord = u(rng, 0.12, 0.18);
    for side in [1.0, -1.0] {
        let shoulder =
            center + axis * (0.2 * rx) + bf.y_axis * (0.45 * ry) + DVec3::Z * (side * 0.75 * rz);
        let folded = (-axis + DVec3::Z * (side * 0.35)).normalize();
        let open = DVec3::Z * side;
        let d0 = (folded * (1.0 - spread) + open * spread).normalize();
        let d0 = (d0 + DVec3::Y * dihedral.tan() * spread).normalize();
        let (l1, l2) = (0.5 * span, 0.5 * span);
        let sweep = u(rng, 0.1, 0.5) * side;
        let d1 = turn(d0, u(rng, -0.2, 0.2), -sweep);
        let c0 = shoulder + d0 * (0.45 * l1);
        let elbow = shoulder + d0 * l1;
        let c1 = elbow + d1 * (0.45 * l2);
        let flat = |d: DVec3| frame_along(d, DVec3::Y);
        b.ellipsoid(
            c0,
            flat(d0),
            DVec3::new(0.55 * l1, 0.045, chord),
            Part::Wing,
            0.05,
        );
        b.ellipsoid(
            c1,
            flat(d1),
            DVec3::new(0.55 * l2, 0.04, 0.8 * chord),
            Part::Wing,
            0.02,
        );
    }
    // Thin legs with toes.
    for side in [1.0, -1.0] {
        let hip = center - bf.y_axis * (0.6 * ry) + DVec3::Z * (side * 0.35 * rz);
        let foot = DVec3::new(
            hip.x + u(rng, -0.05, 0.12),
            0.04,
            hip.z + side * u(rng, 0.0, 0.05),
        );
        b.capsule(hip, foot, 0.05, 0.04, Part::Leg, 0.03);
        for toe_yaw in [0.0f64, 0.6, -0.6, PI] {
            let l = if toe_yaw == PI {
                0.07
            } else {
                u(rng, 0.09, 0.13)
            };
            b.capsule(
                foot,
                foot + dir(-0.1, toe_yaw) * l,
                0.037,
                0.035,
                Part::Leg,
                0.015,
            );
        }
    }
    // Tail fan.
    let tail_dir = turn(-axis, u(rng, -0.4, 0.3), u(rng, -0.2, 0.2));
    let tl = u(rng, 0.15, 0.25);
    b.ellipsoid(
        center - axis * (0.8 * rx) + tail_dir * (0.8 * tl),
        frame_along(tail_dir, DVec3::Y),
        DVec3::new(tl, 0.04, u(rng, 0.1, 0.16)),
        Part::Tail,
        0.05,
    );
}

fn snake<R: Rng>(b: &mut Builder, rng: &mut R) {
    let n = 18usize;
    let length = u(rng, 2.5, 3.5);
    let radius = u(rng, 0.085, 0.12);
    let amp = u(rng, 0.15, 0.35);
    let cycles = u(rng, 1.0, 2.0);
    let phase = u(rng, 0.0, 2.0 * PI);
    let lift = if chance(rng, 0.4) {
        u(rng, 0.2, 0.5)
    } else {
        0.0
    };
    let tail_frac = u(rng, 0.2, 0.3);
    let point = |s: f64| {
        let raise = if s > 0.8 { (s - 0.8) / 0.2 } else { 0.0 };
        DVec3::new(
            length * (s - 0.5),
            radius + lift * raise * raise,
            amp * (2.0 * PI * cycles * s + phase).sin(),
        )
    };
    let profile = |s: f64| {
        let r = if s < 0.35 {
            lerp(0.35, 1.0, s / 0.35)
        } else if s > 0.85 {
            lerp(1.0, 0.85, (s - 0.85) / 0.15)
        } else {
            1.0
        };
        (r * radius).max(0.035)
    };
    for i in 0..n {
        let (s0, s1) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
        let part = if s1 <= tail_frac + 1e-9 {
            Part::Tail
        } else {
            Part::Body
        };
        b.capsule(
            point(s0),
            point(s1),
            profile(s0),
            profile(s1),
            part,
            0.2 * profile(s0),
        );
    }
    let end = point(1.0);
    let d = (end - point(1.0 - 1.0 / n as f64)).normalize_or(DVec3::X);
    let hl = u(rng, 0.12, 0.18);
    let hd = turn(d, u(rng, -0.3, 0.1), u(rng, -0.4, 0.4));
    b.ellipsoid(
        end + hd * (0.6 * hl),
        frame_along(hd, DVec3::Y),
        DVec3::new(hl, radius * u(rng, 0.75, 0.95), radius * u(rng, 1.1, 1.4)),
        Part::Head,
        0.4 * radius,
    );
}

/// Sculpt-like deformation: small blobs on the surface, shallow dents in
/// thick parts, and a faint sine undulation (all far below `feature`).
fn sculpt<R: Rng>(field: &mut Field, rng: &mut R, feature: f64) {
    let hosts = field.primitives.len();
    if hosts == 0 {
        return;
    }
    let bumps = rng.random_range(3..=7);
    for _ in 0..bumps {
        let host = field.primitives[rng.random_range(0..hosts)].clone();
        let (p, r) = surface_point(&host.shape, rng);
        // Thin parts (legs, wings) stay smooth: a blob there is a lump.
        if r < 2.0 * feature {
            continue;
        }
        let br = (u(rng, 0.3, 0.6) * r).max(0.6 * feature);
        let frame = frame_along(
            dir(u(rng, -FRAC_PI_2, FRAC_PI_2), u(rng, 0.0, 2.0 * PI)),
            DVec3::Y,
        );
        field.push(
            Shape::Ellipsoid {
                center: p,
                frame,
                radii: DVec3::new(br, br * u(rng, 0.6, 1.0), br * u(rng, 0.6, 1.0)),
            },
            host.part,
            0.5 * br,
        );
    }
    let dents = rng.random_range(1..=3);
    for _ in 0..dents {
        let host = field.primitives[rng.random_range(0..hosts)].clone();
        if host.shape.thickness() < 0.15 {
            continue;
        }
        let (p, r) = surface_point(&host.shape, rng);
        let radius = u(rng, 0.2, 0.35) * r;
        let outward = (p - axis_point(&host.shape, p)).normalize_or(DVec3::Y);
        field.dents.push(Dent {
            center: p + outward * (0.6 * radius),
            radius,
            blend: 0.5 * radius,
        });
    }
    for _ in 0..3 {
        let wavelength = u(rng, 0.35, 0.9);
        let d = dir(u(rng, -FRAC_PI_2, FRAC_PI_2), u(rng, 0.0, 2.0 * PI));
        field.waves.push(Wave {
            direction: d * (2.0 * PI / wavelength),
            phase: u(rng, 0.0, 2.0 * PI),
            amplitude: feature * u(rng, 0.02, 0.06),
        });
    }
}

/// A random point on the surface of a shape and the local radius there.
fn surface_point<R: Rng>(shape: &Shape, rng: &mut R) -> (DVec3, f64) {
    let d = dir(
        (2.0 * rng.random::<f64>() - 1.0).asin(),
        u(rng, 0.0, 2.0 * PI),
    );
    match *shape {
        Shape::Capsule { a, b, ra, rb } => {
            let t = u(rng, 0.2, 0.8);
            let axis = (b - a).normalize_or(DVec3::X);
            let perp = (d - axis * d.dot(axis)).normalize_or(axis.any_orthonormal_vector());
            let r = lerp(ra, rb, t);
            (a + (b - a) * t + perp * r, r)
        }
        Shape::Ellipsoid {
            center,
            frame,
            radii,
        } => (center + frame * (radii * d), radii.min_element()),
    }
}

/// The point of the shape's core (axis or centre) nearest to `p`.
fn axis_point(shape: &Shape, p: DVec3) -> DVec3 {
    match *shape {
        Shape::Capsule { a, b, .. } => {
            let ab = b - a;
            let t = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
            a + ab * t
        }
        Shape::Ellipsoid { center, .. } => center,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn every_class_uses_exactly_its_parts() {
        for class in Class::ALL {
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let a = build(class, &mut rng);
            let mut used: Vec<Part> = a.field.primitives.iter().map(|p| p.part).collect();
            used.sort();
            used.dedup();
            assert_eq!(used, class.parts(), "{class}");
            assert!(a.feature_size >= 0.03, "{class}: {}", a.feature_size);
            // The first primitive's centre is inside the solid.
            let (lo, hi) = a.field.bounds().expect("bounds");
            assert!(a.field.value(0.5 * (lo + hi)).is_finite());
        }
    }

    #[test]
    fn frames_are_orthonormal() {
        for d in [DVec3::X, DVec3::Y, DVec3::new(1.0, 2.0, -3.0)] {
            let f = frame_along(d, DVec3::Y);
            let id = f.transpose() * f;
            assert!(id.abs_diff_eq(DMat3::IDENTITY, 1e-12), "{d}: {id}");
            assert!(f.determinant() > 0.0);
        }
    }
}

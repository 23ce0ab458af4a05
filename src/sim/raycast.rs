//! Ray casting of the renderer's primitives, in the primitive's own frame: capped tubes
//! (walls, rim annulus, bottom, closed end), boxes (slabs), and the bounding spheres that let
//! most rays skip a tube.

use nalgebra::Vector3;

/// A bounding sphere.
#[derive(Clone, Copy, Debug)]
pub(super) struct Sphere {
    pub(super) centre: Vector3<f64>,
    pub(super) radius2: f64,
}

impl Sphere {
    /// Whether the ray `o + t d` (unit `d`, t ≥ 0) can meet the sphere.
    pub(super) fn may_hit(&self, o: &Vector3<f64>, d: &Vector3<f64>) -> bool {
        let oc = self.centre - o;
        let along = oc.dot(d);
        let off2 = oc.norm_squared() - along * along;
        off2 <= self.radius2 && (along >= 0.0 || oc.norm_squared() <= self.radius2)
    }
}

/// A capped tube's dimensions: opening at the origin, axis along +z, bottom at `z = length`.
pub(super) struct TubeShape {
    /// Inner radius, m.
    pub(super) inner: f64,
    /// Outer radius, m.
    pub(super) outer: f64,
    /// Depth, m.
    pub(super) length: f64,
}

/// The surfaces of a capped tube.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Part {
    /// The outer wall.
    Outer,
    /// The annulus at the opening.
    Rim,
    /// The cavity's wall.
    Inner,
    /// The cavity's bottom.
    Bottom,
    /// The closed end, outside.
    Cap,
}

/// The smallest t > eps of the ray `o + t d` with the infinite cylinder x² + y² = r².
fn cylinder_hits(o: &Vector3<f64>, d: &Vector3<f64>, r: f64) -> [f64; 2] {
    let a = d.x * d.x + d.y * d.y;
    let b = 2.0 * (o.x * d.x + o.y * d.y);
    let c = o.x * o.x + o.y * o.y - r * r;
    let disc = b * b - 4.0 * a * c;
    if a < 1e-12 || disc < 0.0 {
        return [f64::INFINITY; 2];
    }
    let (s, inv) = (disc.sqrt(), 0.5 / a);
    [(-b - s) * inv, (-b + s) * inv]
}

/// First hit of a ray (tube frame) with a capped tube.
pub(super) fn tube_hit(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    t: &TubeShape,
) -> Option<(f64, Part, Vector3<f64>)> {
    let eps = 1e-9;
    let cap = t.length + (t.outer - t.inner);
    let mut best: Option<(f64, Part, Vector3<f64>)> = None;
    let mut consider = |tt: f64, part: Part, normal: Vector3<f64>| {
        if tt > eps && best.is_none_or(|b| tt < b.0) {
            best = Some((tt, part, normal));
        }
    };
    for tt in cylinder_hits(o, d, t.outer) {
        let p = o + d * tt;
        if (0.0..=cap).contains(&p.z) {
            consider(tt, Part::Outer, Vector3::new(p.x, p.y, 0.0).normalize());
        }
    }
    for tt in cylinder_hits(o, d, t.inner) {
        let p = o + d * tt;
        if (0.0..=t.length).contains(&p.z) {
            consider(tt, Part::Inner, -Vector3::new(p.x, p.y, 0.0).normalize());
        }
    }
    if d.z.abs() > 1e-12 {
        let inv_dz = 1.0 / d.z;
        for (z, part, n, lo, hi) in [
            (0.0, Part::Rim, -Vector3::z(), t.inner, t.outer),
            (t.length, Part::Bottom, -Vector3::z(), 0.0, t.inner),
            (cap, Part::Cap, Vector3::z(), 0.0, t.outer),
        ] {
            let tt = (z - o.z) * inv_dz;
            let p = o + d * tt;
            let rho = p.x.hypot(p.y);
            if rho >= lo && rho <= hi {
                consider(tt, part, n);
            }
        }
    }
    best
}

/// Ray–box (slab) intersection in the box frame: the entry distance, the face normal and the
/// face (axis × 2 + positive side).
pub(super) fn box_hit(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    h: &Vector3<f64>,
) -> Option<(f64, Vector3<f64>, usize)> {
    let (mut near, mut far) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut normal = Vector3::zeros();
    let mut face = 0;
    for i in 0..3 {
        if d[i].abs() < 1e-12 {
            if o[i].abs() > h[i] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[i];
        let (mut t0, mut t1) = ((-h[i] - o[i]) * inv, (h[i] - o[i]) * inv);
        let mut n = Vector3::zeros();
        n[i] = -d[i].signum();
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > near {
            near = t0;
            normal = n;
            face = 2 * i + usize::from(n[i] > 0.0);
        }
        far = far.min(t1);
    }
    (near <= far && near > 1e-9).then_some((near, normal, face))
}

/// `v` scaled to unit length (one division, not three).
pub(super) fn unit(v: Vector3<f64>) -> Vector3<f64> {
    v * (1.0 / v.norm())
}

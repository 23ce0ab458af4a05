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
    let mut best: Option<(f64, Part)> = None;
    let mut consider = |tt: f64, part: Part| {
        if tt > eps && best.is_none_or(|b| tt < b.0) {
            best = Some((tt, part));
        }
    };
    for tt in cylinder_hits(o, d, t.outer) {
        if (0.0..=cap).contains(&(o.z + d.z * tt)) {
            consider(tt, Part::Outer);
        }
    }
    for tt in cylinder_hits(o, d, t.inner) {
        if (0.0..=t.length).contains(&(o.z + d.z * tt)) {
            consider(tt, Part::Inner);
        }
    }
    if d.z.abs() > 1e-12 {
        let inv_dz = 1.0 / d.z;
        for (z, part, lo, hi) in [
            (0.0, Part::Rim, t.inner, t.outer),
            (t.length, Part::Bottom, 0.0, t.inner),
            (cap, Part::Cap, 0.0, t.outer),
        ] {
            let tt = (z - o.z) * inv_dz;
            let (x, y) = (o.x + d.x * tt, o.y + d.y * tt);
            let rho2 = x * x + y * y;
            if rho2 >= lo * lo && rho2 <= hi * hi {
                consider(tt, part);
            }
        }
    }
    // The normal of the nearest hit only.
    best.map(|(tt, part)| {
        let p = o + d * tt;
        let normal = match part {
            Part::Outer => unit(Vector3::new(p.x, p.y, 0.0)),
            Part::Inner => -unit(Vector3::new(p.x, p.y, 0.0)),
            Part::Rim | Part::Bottom => -Vector3::z(),
            Part::Cap => Vector3::z(),
        };
        (tt, part, normal)
    })
}

/// Ray–box (slab) intersection in the box frame: the entry distance and the face entered
/// (axis × 2 + positive side; [`face_normal`]).
pub(super) fn box_hit(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    h: &Vector3<f64>,
) -> Option<(f64, usize)> {
    let (mut near, mut far, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0);
    for i in 0..3 {
        let (oi, di, hi) = (o[i], d[i], h[i]);
        if di.abs() < 1e-12 {
            if oi.abs() > hi {
                return None;
            }
            continue;
        }
        let inv = 1.0 / di;
        let (a, b) = ((-hi - oi) * inv, (hi - oi) * inv);
        let (t0, t1) = if a <= b { (a, b) } else { (b, a) };
        if t0 > near {
            near = t0;
            axis = i;
        }
        far = far.min(t1);
    }
    (near <= far && near > 1e-9).then(|| (near, 2 * axis + usize::from(d[axis] < 0.0)))
}

/// The outward normal of a box's face (axis × 2 + positive side).
pub(super) fn face_normal(face: usize) -> Vector3<f64> {
    let mut n = Vector3::zeros();
    n[face / 2] = if face % 2 == 1 { 1.0 } else { -1.0 };
    n
}

/// `v` scaled to unit length (one division, not three).
pub(super) fn unit(v: Vector3<f64>) -> Vector3<f64> {
    v * (1.0 / v.norm())
}

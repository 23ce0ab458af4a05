//! The eye-in-hand renderer of the simulated platform: ray-casts capped tubes (outer wall, rim
//! annulus, inner wall, a bottom with a Landolt-C label), boxes (fixture, table) and a
//! background from a camera pose, with Lambertian plus specular shading and a point light, and
//! forms the image as the camera's [`Sensor`] and [`Response`] say: n × n rays per pixel,
//! optical blur on linear intensity, the response curve, sensor noise, 8 bits. Each tube also
//! gets its body mask and opening mask (what an instance segmenter would give) and its ground
//! truth in the camera frame.

use image::{GrayImage, Luma, Rgb, RgbImage};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::exposure::{Radiance, expose, subsamples};
use crate::robot::{Intrinsics, Iso};

/// A capped tube: opening at the frame origin, axis along local +z, bottom at `z = length`.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderTube {
    /// Identifier (masks and truth are keyed by it).
    pub id: String,
    /// The tube frame in the base frame.
    pub base_from_tube: Iso,
    /// Inner radius, m.
    pub inner: f64,
    /// Outer radius, m.
    pub outer: f64,
    /// Depth, m.
    pub length: f64,
    /// Orientation of the Landolt-C gap on the bottom, rad.
    pub gap_angle: f64,
}

impl RenderTube {
    /// Whether a base-frame point lies in the tube's volume, its cavity included.
    fn contains(&self, p: &Vector3<f64>) -> bool {
        let local = self
            .base_from_tube
            .inverse_transform_point(&Point3::from(*p));
        let cap = self.length + (self.outer - self.inner);
        (-1e-9..=cap).contains(&local.z) && local.x.hypot(local.y) <= self.outer
    }

    /// A sphere around the tube, in the base frame: most rays miss every tube, and this lets
    /// them skip the exact intersection.
    fn bounding_sphere(&self) -> Sphere {
        let cap = self.length + (self.outer - self.inner);
        let centre = self
            .base_from_tube
            .transform_point(&Point3::new(0.0, 0.0, cap / 2.0));
        Sphere {
            centre: centre.coords,
            radius2: self.outer.powi(2) + (cap / 2.0).powi(2) + 1e-12,
        }
    }
}

/// What every ray of one render reuses: the inverse poses and the tubes' bounding spheres.
struct Prepared {
    box_from_base: Vec<Iso>,
    tube_from_base: Vec<Iso>,
    spheres: Vec<Sphere>,
}

impl Prepared {
    fn new(scene: &RenderScene) -> Self {
        Self {
            box_from_base: scene
                .boxes
                .iter()
                .map(|b| b.base_from_box.inverse())
                .collect(),
            tube_from_base: scene
                .tubes
                .iter()
                .map(|t| t.base_from_tube.inverse())
                .collect(),
            spheres: scene
                .tubes
                .iter()
                .map(RenderTube::bounding_sphere)
                .collect(),
        }
    }
}

/// A bounding sphere.
#[derive(Clone, Copy, Debug)]
struct Sphere {
    centre: Vector3<f64>,
    radius2: f64,
}

impl Sphere {
    /// Whether the ray `o + t d` (unit `d`, t ≥ 0) can meet the sphere.
    fn may_hit(&self, o: &Vector3<f64>, d: &Vector3<f64>) -> bool {
        let oc = self.centre - o;
        let along = oc.dot(d);
        let off2 = oc.norm_squared() - along * along;
        off2 <= self.radius2 && (along >= 0.0 || oc.norm_squared() <= self.radius2)
    }
}

/// A box (fixture beam, table) in the base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderBox {
    /// Pose of the box centre.
    pub base_from_box: Iso,
    /// Half extents, m.
    pub half: Vector3<f64>,
    /// Albedo, 0..1 per channel.
    pub colour: [f64; 3],
}

/// What to render and how.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderScene {
    /// Tubes.
    pub tubes: Vec<RenderTube>,
    /// Boxes.
    pub boxes: Vec<RenderBox>,
    /// Point light position, base frame (the room light).
    pub light: Vector3<f64>,
    /// Strength of a light at the camera (an inspection robot's headlight; 0: none), against
    /// the room light's 0.75.
    pub headlight: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
}

/// One ray's colour, the tube it hits and the tube it enters through the aperture.
type Sample = ([f64; 3], Option<usize>, Option<usize>);

/// A tube's ground truth in the camera frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// Tube id.
    pub id: String,
    /// Opening centre in the camera frame, m.
    pub opening_camera_m: [f64; 3],
    /// Inward axis in the camera frame.
    pub axis_camera: [f64; 3],
    /// Pixels of the opening mask.
    pub opening_pixels: usize,
}

/// A rendered view.
pub struct Rendered {
    /// The colour image.
    pub rgb: RgbImage,
    /// Per tube: body mask (any visible surface of the tube, the opening included).
    pub body: Vec<GrayImage>,
    /// Per tube: opening mask (rays entering through the aperture).
    pub opening: Vec<GrayImage>,
    /// Per tube: the truth.
    pub truth: Vec<GroundTruth>,
}

/// What a ray hit first.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hit {
    Background,
    Box {
        index: usize,
        normal: Vector3<f64>,
    },
    Tube {
        index: usize,
        part: Part,
        normal: Vector3<f64>,
        local: Vector3<f64>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Part {
    Outer,
    Rim,
    Inner,
    Bottom,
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
    let s = disc.sqrt();
    [(-b - s) / (2.0 * a), (-b + s) / (2.0 * a)]
}

/// First hit of a ray (tube frame) with a capped tube.
fn tube_hit(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    t: &RenderTube,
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
        for (z, part, n, lo, hi) in [
            (0.0, Part::Rim, -Vector3::z(), t.inner, t.outer),
            (t.length, Part::Bottom, -Vector3::z(), 0.0, t.inner),
            (cap, Part::Cap, Vector3::z(), 0.0, t.outer),
        ] {
            let tt = (z - o.z) / d.z;
            let p = o + d * tt;
            let rho = p.x.hypot(p.y);
            if rho >= lo && rho <= hi {
                consider(tt, part, n);
            }
        }
    }
    best
}

/// Ray–box (slab) intersection in the box frame: the entry distance and the face normal.
fn box_hit(o: &Vector3<f64>, d: &Vector3<f64>, h: &Vector3<f64>) -> Option<(f64, Vector3<f64>)> {
    let (mut near, mut far) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut normal = Vector3::zeros();
    for i in 0..3 {
        if d[i].abs() < 1e-12 {
            if o[i].abs() > h[i] {
                return None;
            }
            continue;
        }
        let (mut t0, mut t1) = ((-h[i] - o[i]) / d[i], (h[i] - o[i]) / d[i]);
        let mut n = Vector3::zeros();
        n[i] = -d[i].signum();
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > near {
            near = t0;
            normal = n;
        }
        far = far.min(t1);
    }
    (near <= far && near > 1e-9).then_some((near, normal))
}

/// Albedo of a tube part at a local point (the bottom carries a Landolt C).
fn tube_albedo(part: Part, local: &Vector3<f64>, t: &RenderTube) -> [f64; 3] {
    match part {
        Part::Outer | Part::Cap => [0.30, 0.32, 0.36],
        Part::Rim => [0.80, 0.80, 0.82],
        Part::Inner => [0.55, 0.55, 0.58],
        Part::Bottom => {
            let rho = local.x.hypot(local.y) / t.inner;
            let angle = (local.y.atan2(local.x) - t.gap_angle).rem_euclid(std::f64::consts::TAU);
            let gap = !(0.35..=std::f64::consts::TAU - 0.35).contains(&angle);
            if (0.35..0.6).contains(&rho) && !gap {
                [0.05, 0.05, 0.05]
            } else {
                [0.95, 0.95, 0.92]
            }
        }
    }
}

impl RenderScene {
    fn trace(&self, prep: &Prepared, origin: &Vector3<f64>, dir: &Vector3<f64>) -> (f64, Hit) {
        let mut best = (f64::INFINITY, Hit::Background);
        for (index, (b, inv)) in self.boxes.iter().zip(&prep.box_from_base).enumerate() {
            let o = inv.transform_point(&Point3::from(*origin)).coords;
            let d = inv.rotation * dir;
            // A pipe is mounted into the fixture: where its volume cuts a box, the box is
            // cut away (a tilted pipe's closed end sits half inside the beam's face).
            if let Some((t, n)) = box_hit(&o, &d, &b.half)
                && t < best.0
                && !self.tubes.iter().zip(&prep.spheres).any(|(tube, sphere)| {
                    sphere.may_hit(origin, dir) && tube.contains(&(origin + dir * t))
                })
            {
                best = (
                    t,
                    Hit::Box {
                        index,
                        normal: b.base_from_box.rotation * n,
                    },
                );
            }
        }
        for (index, tube) in self.tubes.iter().enumerate() {
            if !prep.spheres[index].may_hit(origin, dir) {
                continue;
            }
            let inv = &prep.tube_from_base[index];
            let o = inv.transform_point(&Point3::from(*origin)).coords;
            let d = inv.rotation * dir;
            if let Some((t, part, n)) = tube_hit(&o, &d, tube)
                && t < best.0
            {
                let local = o + d * t;
                best = (
                    t,
                    Hit::Tube {
                        index,
                        part,
                        normal: tube.base_from_tube.rotation * n,
                        local,
                    },
                );
            }
        }
        best
    }

    /// Whether the ray from the camera enters tube `index` through its aperture: it crosses the
    /// opening disk before anything else.
    fn through_opening(
        &self,
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
        index: usize,
        first: f64,
    ) -> bool {
        let tube = &self.tubes[index];
        let inv = tube.base_from_tube.inverse();
        let o = inv.transform_point(&Point3::from(*origin)).coords;
        let d = inv.rotation * dir;
        if d.z.abs() < 1e-12 {
            return false;
        }
        let t = -o.z / d.z;
        let p = o + d * t;
        t > 0.0 && t <= first + 1e-9 && p.x.hypot(p.y) < tube.inner
    }

    /// Ambient plus Lambertian and Blinn–Phong specular terms of the room light and of the
    /// headlight at `camera`.
    fn shade(
        &self,
        point: &Vector3<f64>,
        normal: &Vector3<f64>,
        view: &Vector3<f64>,
        camera: &Vector3<f64>,
        albedo: [f64; 3],
        inside: f64,
    ) -> [f64; 3] {
        let n = if normal.dot(view) > 0.0 {
            -normal
        } else {
            *normal
        };
        let (mut diffuse, mut specular) = (0.0, 0.0);
        for (light, strength) in [(self.light, 0.75), (*camera, self.headlight)] {
            let to_light = (light - point).normalize();
            diffuse += strength * n.dot(&to_light).max(0.0);
            specular += strength * n.dot(&(to_light - view).normalize()).max(0.0).powi(40) * 0.45;
        }
        let light = (0.25 + diffuse) * inside;
        albedo.map(|a| (a * light + specular * inside).clamp(0.0, 1.0))
    }

    /// What the ray through image position `(u, v)` sees.
    fn sample(
        &self,
        prep: &Prepared,
        base_from_camera: &Iso,
        k: &Intrinsics,
        u: f64,
        v: f64,
    ) -> Sample {
        let origin = base_from_camera.translation.vector;
        let dir = (base_from_camera.rotation * k.ray(u, v)).normalize();
        let (t, hit) = self.trace(prep, &origin, &dir);
        let point = origin + dir * t;
        match hit {
            Hit::Background => {
                let g = 0.22 + 0.1 * (v / f64::from(k.height));
                ([g, g * 1.05, g * 1.15], None, None)
            }
            Hit::Box { index, normal } => (
                self.shade(
                    &point,
                    &normal,
                    &dir,
                    &origin,
                    self.boxes[index].colour,
                    1.0,
                ),
                None,
                None,
            ),
            Hit::Tube {
                index,
                part,
                normal,
                local,
            } => {
                let tube = &self.tubes[index];
                let inside = match part {
                    Part::Inner | Part::Bottom => {
                        1.0 - 0.55 * (local.z / tube.length).clamp(0.0, 1.0)
                    }
                    _ => 1.0,
                };
                let colour = self.shade(
                    &point,
                    &normal,
                    &dir,
                    &origin,
                    tube_albedo(part, &local, tube),
                    inside,
                );
                let opening = self
                    .through_opening(&origin, &dir, index, t)
                    .then_some(index);
                (colour, Some(index), opening)
            }
        }
    }

    /// Renders the view of a camera at `base_from_camera`. Pixel `(x, y)` is centred on image
    /// position `(x, y)` (OpenCV's convention) and integrates `k.sensor.supersampling`² rays,
    /// so edges are anti-aliased as a real sensor's are; a mask takes a pixel when at least
    /// half its rays agree. The image is then exposed as `k.sensor` and `k.response` say.
    pub fn render(&self, base_from_camera: &Iso, k: &Intrinsics) -> Rendered {
        let (w, h) = (k.width, k.height);
        let prep = Prepared::new(self);
        let offsets = subsamples(k.sensor.supersampling);
        let pixels: Vec<Sample> = (0..w * h)
            .into_par_iter()
            .map(|i| {
                let (u, v) = (f64::from(i % w), f64::from(i / w));
                let samples: Vec<Sample> = offsets
                    .iter()
                    .map(|(du, dv)| self.sample(&prep, base_from_camera, k, u + du, v + dv))
                    .collect();
                let colour = [0, 1, 2]
                    .map(|c| samples.iter().map(|s| s.0[c]).sum::<f64>() / samples.len() as f64);
                let vote = |pick: fn(&Sample) -> Option<usize>| {
                    samples.iter().filter_map(pick).find(|&t| {
                        2 * samples.iter().filter(|s| pick(s) == Some(t)).count() >= samples.len()
                    })
                };
                (colour, vote(|s| s.1), vote(|s| s.2))
            })
            .collect();
        let mut radiance = Radiance::new(w, h);
        let mut body: Vec<GrayImage> = self.tubes.iter().map(|_| GrayImage::new(w, h)).collect();
        let mut opening: Vec<GrayImage> = self.tubes.iter().map(|_| GrayImage::new(w, h)).collect();
        for (i, (colour, b, o)) in pixels.iter().enumerate() {
            let (x, y) = (i as u32 % w, i as u32 / w);
            radiance.put_pixel(x, y, Rgb(colour.map(|c| c as f32)));
            if let Some(b) = b {
                body[*b].put_pixel(x, y, Luma([255]));
            }
            if let Some(o) = o {
                opening[*o].put_pixel(x, y, Luma([255]));
            }
        }
        let rgb = expose(radiance, &k.sensor, k.response, self.seed);
        let camera_from_base = base_from_camera.inverse();
        let truth = self
            .tubes
            .iter()
            .zip(&opening)
            .map(|(t, mask)| {
                let o = camera_from_base
                    .transform_point(&Point3::from(t.base_from_tube.translation.vector))
                    .coords;
                let a = camera_from_base.rotation * (t.base_from_tube.rotation * Vector3::z());
                GroundTruth {
                    id: t.id.clone(),
                    opening_camera_m: o.into(),
                    axis_camera: a.into(),
                    opening_pixels: mask.pixels().filter(|p| p.0[0] > 0).count(),
                }
            })
            .collect();
        Rendered {
            rgb,
            body,
            opening,
            truth,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> (RenderScene, Iso, Intrinsics) {
        // A tube 30 cm in front of the camera, facing it, tilted 20° about x.
        let camera = Iso::identity();
        let tube = RenderTube {
            id: "t".to_owned(),
            base_from_tube: Iso::from_parts(
                nalgebra::Translation3::new(0.0, 0.0, 0.3),
                nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 20f64.to_radians()),
            ),
            inner: 0.025,
            outer: 0.03,
            length: 0.055,
            gap_angle: 0.0,
        };
        let s = RenderScene {
            tubes: vec![tube],
            boxes: Vec::new(),
            light: Vector3::new(0.0, -0.5, 0.0),
            headlight: 0.0,
            seed: 1,
        };
        (s, camera, Intrinsics::default())
    }

    #[test]
    fn the_opening_mask_is_the_projected_aperture_inside_the_body() {
        let (s, camera, k) = scene();
        let r = s.render(&camera, &k);
        let opening = r.opening[0].pixels().filter(|p| p.0[0] > 0).count();
        let body = r.body[0].pixels().filter(|p| p.0[0] > 0).count();
        // The aperture of 25 mm at 30 cm, foreshortened by cos 20°: π (615·0.025/0.3)² cos 20°.
        let expected =
            std::f64::consts::PI * (615.0 * 0.025 / 0.3f64).powi(2) * 20f64.to_radians().cos();
        assert!(
            (opening as f64 - expected).abs() / expected < 0.06,
            "{opening} vs {expected:.0}"
        );
        assert!(body > opening);
        for (b, o) in r.body[0].pixels().zip(r.opening[0].pixels()) {
            assert!(o.0[0] == 0 || b.0[0] > 0, "opening pixels are body pixels");
        }
        let t = &r.truth[0];
        assert!((t.opening_camera_m[2] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn noise_is_seeded() {
        let (mut s, camera, k) = scene();
        let a = s.render(&camera, &k).rgb;
        assert_eq!(a, s.render(&camera, &k).rgb);
        s.seed = 2;
        assert_ne!(a, s.render(&camera, &k).rgb, "another seed, other noise");
    }
}

//! The eye-in-hand renderer of the simulated platform: ray-casts capped tubes (outer wall, rim
//! annulus, inner wall, a bottom with a chart of Landolt C's), boxes (fixture, table) and a
//! background from a camera pose, with Lambertian plus specular shading and a point light, and
//! forms the image as the camera's [`Sensor`] and [`Response`] say: n × n rays per pixel,
//! optical blur on linear intensity, the response curve, sensor noise, 8 bits. Each tube also
//! gets its body mask and opening mask (what an instance segmenter would give) and its ground
//! truth in the camera frame.

use image::{GrayImage, RgbImage};
use nalgebra::{Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::conditions::{Conditions, vignette};
use super::exposure::{expose, sensor_noise};
use super::raycast::{Part, Sphere, TubeShape, box_hit, face_normal, tube_hit, unit};
use crate::observe::Chart;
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
    /// The chart on the bottom.
    pub chart: Chart,
    /// The chart frame's `right` and `up` in the tube frame (both in its x-y plane).
    pub chart_axes: [Vector3<f64>; 2],
}

impl RenderTube {
    /// Whether a point (tube frame) lies in the tube's volume, its cavity included.
    fn contains(&self, local: &Vector3<f64>) -> bool {
        let cap = self.length + (self.outer - self.inner);
        (-1e-9..=cap).contains(&local.z)
            && local.x * local.x + local.y * local.y <= self.outer * self.outer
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

/// What every ray of one render reuses: each primitive's frame as seen from the camera, and
/// each tube's bounding sphere with the image rectangle it projects into.
pub(super) struct Prepared {
    boxes: Vec<Frame>,
    tubes: Vec<Frame>,
    spheres: Vec<Sphere>,
    /// Per tube: the pixels (`u0, v0, u1, v1`) outside which no ray can meet its sphere.
    pub(super) rects: Vec<[f64; 4]>,
    /// Per box: the pixels outside which no ray can meet it.
    box_rects: Vec<[f64; 4]>,
}

/// A primitive's frame: the camera's position in it and the rotation into it.
struct Frame {
    origin: Vector3<f64>,
    rotation: Matrix3<f64>,
}

impl Frame {
    fn new(local_from_base: &Iso, camera: &Vector3<f64>) -> Self {
        Self {
            origin: local_from_base
                .transform_point(&Point3::from(*camera))
                .coords,
            rotation: *local_from_base.rotation.matrix(),
        }
    }
}

impl Prepared {
    pub(super) fn new(scene: &RenderScene, base_from_camera: &Iso, k: &Intrinsics) -> Self {
        let camera = base_from_camera.translation.vector;
        let camera_from_base = base_from_camera.inverse();
        let spheres: Vec<Sphere> = scene
            .tubes
            .iter()
            .map(RenderTube::bounding_sphere)
            .collect();
        Self {
            boxes: scene
                .boxes
                .iter()
                .map(|b| Frame::new(&b.base_from_box.inverse(), &camera))
                .collect(),
            tubes: scene
                .tubes
                .iter()
                .map(|t| Frame::new(&t.base_from_tube.inverse(), &camera))
                .collect(),
            rects: spheres
                .iter()
                .map(|s| {
                    let r = s.radius2.sqrt();
                    let cube = box_corners(
                        Iso::translation(s.centre.x, s.centre.y, s.centre.z),
                        Vector3::repeat(r),
                    );
                    projected_rect(cube, &camera_from_base, k)
                })
                .collect(),
            box_rects: scene
                .boxes
                .iter()
                .map(|b| projected_rect(box_corners(b.base_from_box, b.half), &camera_from_base, k))
                .collect(),
            spheres,
        }
    }

    /// Whether the ray through `(u, v)` in direction `dir` (base frame) may meet tube `i`.
    fn may_hit(&self, i: usize, at: (f64, f64), camera: &Vector3<f64>, dir: &Vector3<f64>) -> bool {
        inside(&self.rects[i], at) && self.spheres[i].may_hit(camera, dir)
    }
}

/// The image rectangle containing the projection of the convex hull of `corners` (base
/// frame): that of the projected corners (the projection of a convex set in front of the
/// camera is the hull of its corners'), one pixel wider; the whole plane when a corner is not
/// in front.
fn projected_rect(
    corners: impl Iterator<Item = Point3<f64>>,
    camera_from_base: &Iso,
    k: &Intrinsics,
) -> [f64; 4] {
    let mut rect = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for corner in corners {
        let p = camera_from_base.transform_point(&corner);
        if p.z <= 1e-6 {
            return [
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::INFINITY,
            ];
        }
        let (u, v) = (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy);
        rect = [
            rect[0].min(u),
            rect[1].min(v),
            rect[2].max(u),
            rect[3].max(v),
        ];
    }
    [rect[0] - 1.0, rect[1] - 1.0, rect[2] + 1.0, rect[3] + 1.0]
}

/// The eight corners of a box of half extents `half` at `pose`.
fn box_corners(pose: Iso, half: Vector3<f64>) -> impl Iterator<Item = Point3<f64>> {
    (0..8).map(move |corner: u32| {
        let sign = |bit: u32, h: f64| if corner & (1 << bit) == 0 { -h } else { h };
        pose.transform_point(&Point3::new(
            sign(0, half.x),
            sign(1, half.y),
            sign(2, half.z),
        ))
    })
}

/// Whether `(u, v)` lies in `rect`.
fn inside(rect: &[f64; 4], (u, v): (f64, f64)) -> bool {
    (rect[0]..=rect[2]).contains(&u) && (rect[1]..=rect[3]).contains(&v)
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
    /// The reference mode: every pixel integrates all its rays (the renderer before it
    /// interpolated flat surfaces; several times slower). Tests compare against it.
    pub every_ray: bool,
    /// What a lab's light and lens add (none by default).
    pub conditions: Conditions,
}

/// What one ray sees: its colour, the tube it hits, the tube it enters through the aperture,
/// the surface it hits ([`Surface::key`]: a pixel whose neighbourhood sees one surface is
/// shaded smoothly), and whether detail finer than a pixel is near (a chart's stroke).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Sample {
    pub(super) colour: [f64; 3],
    pub(super) body: Option<u32>,
    pub(super) opening: Option<u32>,
    pub(super) surface: u64,
    pub(super) fine: bool,
}

/// A surface of the scene over which shading varies smoothly: no edge, no change of albedo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Surface {
    Background,
    /// A box and the face (axis × 2 + positive side).
    Box(usize, usize),
    /// A tube, its part, whether the point is on the chart's ink, whether the ray entered
    /// through the aperture, and whether the room light reaches the point.
    Tube(usize, Part, bool, bool, bool),
}

impl Surface {
    /// The surface as one number (equal for equal surfaces).
    fn key(self) -> u64 {
        match self {
            Self::Background => 0,
            Self::Box(index, face) => 1 << 62 | (index as u64) << 3 | face as u64,
            Self::Tube(index, part, ink, opening, lit) => {
                2 << 62
                    | (index as u64) << 6
                    | (part as u64) << 3
                    | u64::from(lit) << 2
                    | u64::from(ink) << 1
                    | u64::from(opening)
            }
        }
    }
}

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
        face: usize,
        normal: Vector3<f64>,
    },
    Tube {
        index: usize,
        part: Part,
        normal: Vector3<f64>,
        /// The point hit and the ray's direction, in the tube frame.
        local: Vector3<f64>,
        direction: Vector3<f64>,
    },
}

/// Whether a point of the bottom (tube frame) is on the chart's ink, and whether the ink's
/// edge passes within `margin` (m) of it.
fn on_ink(local: &Vector3<f64>, t: &RenderTube, margin: f64) -> (bool, bool) {
    let [right, up] = &t.chart_axes;
    let (x, y) = (local.dot(right), local.dot(up));
    (t.chart.on_ink(x, y), t.chart.near_edge(x, y, margin))
}

/// Albedo of a tube part (the bottom's `ink` is the chart's).
fn tube_albedo(part: Part, ink: bool, darker: f64) -> [f64; 3] {
    let wall = |c: [f64; 3]| c.map(|v| v * (1.0 - darker));
    match part {
        Part::Outer | Part::Cap => wall([0.30, 0.32, 0.36]),
        Part::Rim => wall([0.80, 0.80, 0.82]),
        Part::Inner => wall([0.55, 0.55, 0.58]),
        Part::Bottom if ink => [0.05, 0.05, 0.05],
        Part::Bottom => [0.95, 0.95, 0.92],
    }
}

impl RenderScene {
    /// The first hit of the ray from the camera at `origin` through pixel position `at`.
    fn trace(
        &self,
        prep: &Prepared,
        at: (f64, f64),
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
    ) -> (f64, Hit) {
        let mut best = (f64::INFINITY, Hit::Background);
        for (index, (b, frame)) in self.boxes.iter().zip(&prep.boxes).enumerate() {
            if !inside(&prep.box_rects[index], at) {
                continue;
            }
            let d = frame.rotation * dir;
            // A pipe is mounted into the fixture: where its volume cuts a box, the box is
            // cut away (a tilted pipe's closed end sits half inside the beam's face).
            if let Some((t, face)) = box_hit(&frame.origin, &d, &b.half)
                && t < best.0
                && !self.tubes.iter().enumerate().any(|(i, tube)| {
                    let frame = &prep.tubes[i];
                    prep.may_hit(i, at, origin, dir)
                        && tube.contains(&(frame.origin + frame.rotation * (dir * t)))
                })
            {
                best = (
                    t,
                    Hit::Box {
                        index,
                        face,
                        normal: b.base_from_box.rotation * face_normal(face),
                    },
                );
            }
        }
        for (index, tube) in self.tubes.iter().enumerate() {
            if !prep.may_hit(index, at, origin, dir) {
                continue;
            }
            let frame = &prep.tubes[index];
            let (o, d) = (frame.origin, frame.rotation * dir);
            let shape = TubeShape {
                inner: tube.inner,
                outer: tube.outer,
                length: tube.length,
            };
            if let Some((t, part, n)) = tube_hit(&o, &d, &shape)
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
                        direction: d,
                    },
                );
            }
        }
        best
    }

    /// Whether the room light reaches `local`, a point inside tube `index` (tube frame): the
    /// segment to the light leaves through the opening disk (the tube is convex inside, so
    /// crossing the disk is all it takes).
    fn room_light_enters(&self, index: usize, local: &Vector3<f64>) -> bool {
        let tube = &self.tubes[index];
        let light = tube
            .base_from_tube
            .inverse_transform_point(&Point3::from(self.light));
        let l = light.coords;
        if l.z >= 0.0 || local.z <= 0.0 {
            return l.z < 0.0;
        }
        let s = local.z / (local.z - l.z);
        let p = local + (l - local) * s;
        p.x * p.x + p.y * p.y < tube.inner * tube.inner
    }

    /// Whether the ray from the camera enters tube `index` through its aperture: it crosses the
    /// opening disk before anything else (`d`: its direction in the tube frame).
    fn through_opening(&self, prep: &Prepared, d: &Vector3<f64>, index: usize, first: f64) -> bool {
        let tube = &self.tubes[index];
        let o = prep.tubes[index].origin;
        if d.z.abs() < 1e-12 {
            return false;
        }
        let t = -o.z / d.z;
        let p = o + d * t;
        t > 0.0 && t <= first + 1e-9 && p.x * p.x + p.y * p.y < tube.inner * tube.inner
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
        (inside, room_lit): (f64, bool),
    ) -> [f64; 3] {
        let n = if normal.dot(view) > 0.0 {
            -normal
        } else {
            *normal
        };
        let (mut diffuse, mut specular) = (0.0, 0.0);
        let room = if room_lit { 0.75 } else { 0.0 };
        for (light, strength) in [(self.light, room), (*camera, self.headlight)] {
            let to_light = unit(light - point);
            diffuse += strength * n.dot(&to_light).max(0.0);
            specular += strength * n.dot(&unit(to_light - view)).max(0.0).powi(40) * 0.45;
        }
        let light = (0.25 + diffuse) * inside;
        albedo.map(|a| (a * light + specular * inside).clamp(0.0, 1.0))
    }

    /// What the ray through image position `(u, v)` sees.
    pub(super) fn sample(
        &self,
        prep: &Prepared,
        base_from_camera: &Iso,
        k: &Intrinsics,
        u: f64,
        v: f64,
    ) -> Sample {
        let origin = base_from_camera.translation.vector;
        let dir = unit(base_from_camera.rotation * k.ray(u, v));
        let (t, hit) = self.trace(prep, (u, v), &origin, &dir);
        let point = origin + dir * t;
        match hit {
            Hit::Background => {
                let g = 0.22 + 0.1 * (v / f64::from(k.height));
                Sample {
                    colour: [g, g * 1.05, g * 1.15],
                    body: None,
                    opening: None,
                    surface: Surface::Background.key(),
                    fine: false,
                }
            }
            Hit::Box {
                index,
                face,
                normal,
            } => Sample {
                colour: self.shade(
                    &point,
                    &normal,
                    &dir,
                    &origin,
                    self.boxes[index].colour,
                    (1.0, true),
                ),
                body: None,
                opening: None,
                surface: Surface::Box(index, face).key(),
                fine: false,
            },
            Hit::Tube {
                index,
                part,
                normal,
                local,
                direction,
            } => {
                let tube = &self.tubes[index];
                let inside = match part {
                    Part::Inner | Part::Bottom => {
                        1.0 - 0.55 * (local.z / tube.length).clamp(0.0, 1.0)
                    }
                    _ => 1.0,
                };
                // A pixel's rays fall within a pixel of its centre: t / f across the ray,
                // stretched by the incidence on the bottom.
                let margin = t / (k.fx.min(k.fy) * normal.dot(&dir).abs().max(1e-3));
                let (ink, fine) = match part {
                    Part::Bottom => on_ink(&local, tube, margin),
                    _ => (false, false),
                };
                let room_lit = !self.conditions.rim_shadow
                    || !matches!(part, Part::Inner | Part::Bottom)
                    || self.room_light_enters(index, &local);
                let colour = self.shade(
                    &point,
                    &normal,
                    &dir,
                    &origin,
                    tube_albedo(part, ink, self.conditions.darker_tube),
                    (inside, room_lit),
                );
                let entered = self.through_opening(prep, &direction, index, t);
                Sample {
                    colour,
                    body: Some(index as u32),
                    opening: entered.then_some(index as u32),
                    surface: Surface::Tube(index, part, ink, entered, room_lit).key(),
                    fine,
                }
            }
        }
    }

    /// Renders the view of a camera at `base_from_camera`. Pixel `(x, y)` is centred on image
    /// position `(x, y)` (OpenCV's convention) and integrates `k.sensor.supersampling`² rays
    /// where it matters (see `cast`), so edges are anti-aliased as a real sensor's are; a mask
    /// takes a pixel when at least half its rays agree. The image is then exposed as
    /// `k.sensor` and `k.response` say.
    ///
    /// It runs on rayon's pool (`rayon::scope` moves a caller from outside onto a worker), so
    /// its few sequential steps do not share the cores with the pool's idle workers.
    pub fn render(&self, base_from_camera: &Iso, k: &Intrinsics) -> Rendered {
        rayon::scope(|_| self.render_on_pool(base_from_camera, k))
    }

    fn render_on_pool(&self, base_from_camera: &Iso, k: &Intrinsics) -> Rendered {
        let prep = Prepared::new(self, base_from_camera, k);
        let values = 3 * k.width as usize * k.height as usize;
        // The noise is one sequential stream: drawn while the rays are cast.
        let (noise, cast) = rayon::join(
            || sensor_noise(self.seed, values),
            || self.cast(&prep, base_from_camera, k),
        );
        let mut radiance = cast.radiance;
        vignette(&mut radiance, self.conditions.vignetting);
        let rgb = expose(radiance, &k.sensor, k.response, &noise);
        let camera_from_base = base_from_camera.inverse();
        let truth = self
            .tubes
            .iter()
            .zip(cast.opening_pixels)
            .map(|(t, opening_pixels)| {
                let o = camera_from_base
                    .transform_point(&Point3::from(t.base_from_tube.translation.vector))
                    .coords;
                let a = camera_from_base.rotation * (t.base_from_tube.rotation * Vector3::z());
                GroundTruth {
                    id: t.id.clone(),
                    opening_camera_m: o.into(),
                    axis_camera: a.into(),
                    opening_pixels,
                }
            })
            .collect();
        Rendered {
            rgb,
            body: cast.body,
            opening: cast.opening,
            truth,
        }
    }
}

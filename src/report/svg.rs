//! Orthographic SVG drawings of 3-D line segments, and wireframes of the shapes cylrun uses.

use std::fmt::Write;

use nalgebra::{Point3, Vector3};

/// Which orthographic view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    /// Looking down: x right, y up.
    Top,
    /// Looking from the side: x right, z up.
    Side,
}

impl Projection {
    fn project(self, p: &Vector3<f64>) -> (f64, f64) {
        match self {
            Self::Top => (p.x, p.y),
            Self::Side => (p.x, p.z),
        }
    }
}

/// A projected segment with its CSS class.
type Segment2 = ((f64, f64), (f64, f64), &'static str);

/// Segments collected per CSS class, scaled to fit when rendered.
pub struct Svg {
    view: Projection,
    segments: Vec<Segment2>,
}

impl Svg {
    /// An empty drawing.
    pub fn new(view: Projection) -> Self {
        Self {
            view,
            segments: Vec::new(),
        }
    }

    /// Adds segments drawn with `class` (`obstacle`, `target`, `robot`, `axis`, `frustum`).
    pub fn segments(&mut self, segments: &[(Vector3<f64>, Vector3<f64>)], class: &'static str) {
        for (a, b) in segments {
            self.segments
                .push((self.view.project(a), self.view.project(b), class));
        }
    }

    /// The drawing, fitted into `width × height` pixels around the robot and target (obstacles
    /// larger than the view are clipped).
    pub fn render(&self, width: f64, height: f64) -> String {
        let focus: Vec<(f64, f64)> = self
            .segments
            .iter()
            .filter(|s| s.2 != "obstacle")
            .flat_map(|s| [s.0, s.1])
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (x, y) in &focus {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (-0.5, 0.5, -0.5, 0.5);
        }
        let margin = 0.08;
        let (x0, x1, y0, y1) = (x0 - margin, x1 + margin, y0 - margin, y1 + margin);
        let scale = (width / (x1 - x0)).min(height / (y1 - y0));
        let map = |(x, y): (f64, f64)| ((x - x0) * scale, height - (y - y0) * scale);
        let mut out = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\">\
             <style>.obstacle{{stroke:#9aa0a6}}.target{{stroke:#d97706}}.robot{{stroke:#1a5fb4}}.axis{{stroke:#d97706;stroke-dasharray:4 3}}.frustum{{stroke:#2a8a3e}}line{{stroke-width:1}}</style>\
             <rect width=\"{width:.0}\" height=\"{height:.0}\" fill=\"#fafafa\" stroke=\"#ddd\"/>"
        );
        for (a, b, class) in &self.segments {
            let (p, q) = (map(*a), map(*b));
            let _ = write!(
                out,
                "<line class=\"{class}\" x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\"/>",
                p.0, p.1, q.0, q.1
            );
        }
        let bar = 0.1 * scale;
        let _ = write!(
            out,
            "<line x1=\"8\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#333\" stroke-width=\"2\"/><text x=\"8\" y=\"{:.1}\" font-size=\"10\">10 cm</text></svg>",
            8.0 + bar,
            height - 14.0,
            y = height - 8.0
        );
        out
    }
}

/// Wireframes in the base frame.
pub mod wireframe {
    use super::{Point3, Vector3};
    use crate::platform::Geometry;
    use crate::robot::{Intrinsics, Iso, Shape};

    type Segments = Vec<(Vector3<f64>, Vector3<f64>)>;

    fn at(pose: &Iso, x: f64, y: f64, z: f64) -> Vector3<f64> {
        pose.transform_point(&Point3::new(x, y, z)).coords
    }

    fn cuboid(pose: &Iso, h: [f64; 3]) -> Segments {
        let corner = |i: usize| {
            let s = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            at(pose, s(1) * h[0], s(2) * h[1], s(4) * h[2])
        };
        let mut out = Vec::new();
        for i in 0..8 {
            for bit in [1, 2, 4] {
                if i & bit == 0 {
                    out.push((corner(i), corner(i | bit)));
                }
            }
        }
        out
    }

    /// A cylinder along local z from `z0` to `z1`: two circles and four generators.
    fn cylinder(pose: &Iso, radius: f64, z0: f64, z1: f64) -> Segments {
        let n = 16;
        let point = |k: usize, z: f64| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            at(pose, radius * a.cos(), radius * a.sin(), z)
        };
        let mut out = Vec::new();
        for k in 0..n {
            out.push((point(k, z0), point(k + 1, z0)));
            out.push((point(k, z1), point(k + 1, z1)));
            if k % 4 == 0 {
                out.push((point(k, z0), point(k, z1)));
            }
        }
        out
    }

    /// An obstacle's wireframe.
    pub fn geometry(g: &Geometry, pose: &Iso) -> Segments {
        match *g {
            Geometry::Box { size_m } => {
                cuboid(pose, [size_m[0] / 2.0, size_m[1] / 2.0, size_m[2] / 2.0])
            }
            Geometry::Cylinder { radius_m, length_m }
            | Geometry::Capsule { radius_m, length_m } => {
                cylinder(pose, radius_m, -length_m / 2.0, length_m / 2.0)
            }
            Geometry::Sphere { radius_m } => {
                let mut out = cylinder(pose, radius_m, 0.0, 0.0);
                out.extend(cylinder(
                    &(pose * Iso::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)),
                    radius_m,
                    0.0,
                    0.0,
                ));
                out
            }
            Geometry::Tube {
                inner_radius_m,
                outer_radius_m,
                length_m,
            } => {
                let mut out = cylinder(pose, outer_radius_m, 0.0, length_m);
                out.extend(cylinder(pose, inner_radius_m, 0.0, 0.0));
                out
            }
        }
    }

    /// A robot shape's wireframe.
    pub fn shape(s: &Shape, pose: &Iso) -> Segments {
        match *s {
            Shape::Cuboid { half } => cuboid(pose, [half.x, half.y, half.z]),
            Shape::Capsule {
                half_length,
                radius,
            } => cylinder(pose, radius, -half_length, half_length),
            Shape::Cylinder {
                half_length,
                radius,
            } => cylinder(pose, radius, -half_length, half_length),
            Shape::Sphere { radius } => cylinder(pose, radius, 0.0, 0.0),
        }
    }

    /// The camera's viewing pyramid to `depth`.
    pub fn frustum(camera: &Iso, intrinsics: &Intrinsics, depth: f64) -> Segments {
        let (w, h) = (f64::from(intrinsics.width), f64::from(intrinsics.height));
        let corners: Vec<Vector3<f64>> = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
            .iter()
            .map(|&(u, v)| {
                camera
                    .transform_point(&Point3::from(intrinsics.ray(u, v) * depth))
                    .coords
            })
            .collect();
        let c = camera.translation.vector;
        let mut out: Segments = corners.iter().map(|p| (c, *p)).collect();
        for i in 0..4 {
            out.push((corners[i], corners[(i + 1) % 4]));
        }
        out
    }
}

/// Escapes text for HTML and SVG.
pub(super) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

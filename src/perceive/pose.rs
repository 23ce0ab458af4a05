//! From the rim ellipse to two 3-D hypotheses: eq:ellipse_geometry, the bounded centre
//! corrections of eq:center_candidates_2d, and eq:center_candidates_3d, eq:axis_candidates —
//! or, beyond the paper, the exact pose of a circle from its projected conic.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::ellipse::Ellipse;
use crate::robot::Intrinsics;

/// Implements eq:ellipse_geometry: `Z_e = f_x D / A_e`, `ρ = B_e / A_e`, `τ = acos ρ`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct EllipseGeometry {
    /// Z_e: depth of the opening, m.
    pub depth_m: f64,
    /// ρ.
    pub ratio: f64,
    /// τ: inclination, rad.
    pub inclination_rad: f64,
}

/// eq:ellipse_geometry for an opening of diameter `d` (m).
pub fn ellipse_geometry(e: &Ellipse, k: &Intrinsics, d: f64) -> EllipseGeometry {
    let ratio = (e.minor / e.major).clamp(0.0, 1.0);
    EllipseGeometry {
        depth_m: k.fx * d / e.major,
        ratio,
        inclination_rad: ratio.acos(),
    }
}

/// d_m = [cos(θ_e + π/2), sin(θ_e + π/2)]: the image minor-axis direction.
pub fn minor_direction(e: &Ellipse) -> (f64, f64) {
    let t = e.angle + std::f64::consts::FRAC_PI_2;
    (t.cos(), t.sin())
}

/// One hypothesis P_s = (C_s, a_s) with its image centre.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Pose {
    /// s ∈ {−1, +1}.
    pub sign: i8,
    /// p_s, px.
    pub center_px: (f64, f64),
    /// C_s in the camera frame, m.
    pub opening_camera_m: [f64; 3],
    /// a_s in the camera frame (into the cavity).
    pub axis_camera: [f64; 3],
}

/// Implements eq:center_candidates_2d, eq:center_candidates_3d and eq:axis_candidates:
/// `p_s = [u_e, v_e] + s Δc d_m` with `Δc = min(k_c A_e (1 − ρ), k_max B_e)`,
/// `C_s = [(u_s − c_x) Z_e / f_x, (v_s − c_y) Z_e / f_y, Z_e]`,
/// `a_s = normalize([−s sin τ d_m,x, −s sin τ d_m,y, cos τ])`.
///
/// With `from_ray` (beyond the paper) `a_s` is taken relative to the viewing ray through
/// `C_s` instead of the optical axis: the inclination τ is measured from the ray, so an
/// opening off the image centre gets no bias of the ray's angle.
pub fn hypotheses(
    e: &Ellipse,
    g: &EllipseGeometry,
    k: &Intrinsics,
    kc: f64,
    kmax: f64,
    from_ray: bool,
) -> [Pose; 2] {
    let dm = minor_direction(e);
    let shift = (kc * e.major * (1.0 - g.ratio)).min(kmax * e.minor);
    let (s_tau, c_tau) = g.inclination_rad.sin_cos();
    [-1i8, 1].map(|sign| {
        let s = f64::from(sign);
        let (u, v) = (e.u + s * shift * dm.0, e.v + s * shift * dm.1);
        let z = g.depth_m;
        let c = Vector3::new((u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z);
        let mut a = Vector3::new(-s * s_tau * dm.0, -s * s_tau * dm.1, c_tau).normalize();
        if from_ray {
            let to_ray = nalgebra::Rotation3::rotation_between(&Vector3::z(), &c.normalize())
                .unwrap_or_else(nalgebra::Rotation3::identity);
            a = to_ray * a;
        }
        Pose {
            sign,
            center_px: (u, v),
            opening_camera_m: c.into(),
            axis_camera: a.into(),
        }
    })
}

/// g_s: the normalized image projection of the axis at the hypothesis' centre.
pub fn image_axis(p: &Pose, k: &Intrinsics) -> (f64, f64) {
    let c = Vector3::from(p.opening_camera_m);
    let a = Vector3::from(p.axis_camera);
    let far = c + a * 0.01;
    let (Some(p0), Some(p1)) = (k.project(&c), k.project(&far)) else {
        return (0.0, 0.0);
    };
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let n = dx.hypot(dy);
    if n < 1e-12 {
        (0.0, 0.0)
    } else {
        (dx / n, dy / n)
    }
}

/// The two exact poses of a circle of diameter `d` whose image is `e` (beyond the paper,
/// which approximates them): the rim's image is the cone `Xᵀ Q X = 0` with `Q = Kᵀ C K`;
/// in Q's eigenbasis (λ₁ ≥ λ₂ > 0 > λ₃) the planes that cut it in a circle have normals
/// `n = (±√((λ₁−λ₂)/(λ₁−λ₃)), 0, √((λ₂−λ₃)/(λ₁−λ₃)))`, and the circle of radius r lies at
/// `C = r/√(−λ₁λ₃) · (±λ₃ √((λ₁−λ₂)/(λ₁−λ₃)), 0, λ₁ √((λ₂−λ₃)/(λ₁−λ₃)))`.
/// No near-centre or small-tilt approximation: exact for any position in the image. The
/// sign of each hypothesis follows the paper's convention, the side of the ellipse centre its
/// projected centre lies on along `d_m`.
pub fn conic_hypotheses(e: &Ellipse, k: &Intrinsics, d: f64) -> Option<[Pose; 2]> {
    let kmat = Matrix3::new(k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
    let mut q = kmat.transpose() * e.matrix() * kmat;
    // Two eigenvalues of one sign, one of the other: make the lone one negative.
    if q.determinant() > 0.0 {
        q = -q;
    }
    let eig = q.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let [l1, l2, l3] = order.map(|i| eig.eigenvalues[i]);
    if !(l2 > 0.0 && l3 < 0.0) {
        return None;
    }
    let v = Matrix3::from_columns(&order.map(|i| eig.eigenvectors.column(i).into_owned()));
    let g = ((l2 - l3) / (l1 - l3)).sqrt();
    let h = ((l1 - l2) / (l1 - l3)).max(0.0).sqrt();
    let scale = d / 2.0 / (-l1 * l3).sqrt();
    let dm = minor_direction(e);
    let poses = [-1.0, 1.0].map(|s: f64| {
        let mut c = v * Vector3::new(s * l3 * h, 0.0, l1 * g) * scale;
        let mut n = v * Vector3::new(s * h, 0.0, g);
        if c.z < 0.0 {
            c = -c;
        }
        if n.dot(&c) < 0.0 {
            n = -n;
        }
        let p = k.project(&c).unwrap_or((e.u, e.v));
        let side = (p.0 - e.u) * dm.0 + (p.1 - e.v) * dm.1;
        (side, p, c, n.normalize())
    });
    // Label by side; at a frontal view both sides coincide and the order decides.
    let (a, b) = if poses[0].0 <= poses[1].0 {
        (poses[0], poses[1])
    } else {
        (poses[1], poses[0])
    };
    Some([(-1i8, a), (1i8, b)].map(|(sign, (_, p, c, n))| Pose {
        sign,
        center_px: p,
        opening_camera_m: c.into(),
        axis_camera: n.into(),
    }))
}

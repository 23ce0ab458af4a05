//! Ellipses: the numerically stable direct least-squares fit of Halíř and Flusser (1998), a
//! reformulation of Fitzgibbon et al. (1999), and conversions between the conic and the
//! geometric form.

use nalgebra::{Matrix2, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// An ellipse `e = (u_e, v_e, A_e, B_e, θ_e)`: centre, full major and minor axis lengths
/// (`A ≥ B`, pixels), and the major axis angle (rad, from the image x axis).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Ellipse {
    /// u_e, px.
    pub u: f64,
    /// v_e, px.
    pub v: f64,
    /// A_e: major axis length, px.
    pub major: f64,
    /// B_e: minor axis length, px.
    pub minor: f64,
    /// θ_e: major axis angle, rad.
    pub angle: f64,
}

/// Conic coefficients `a x² + b xy + c y² + d x + e y + f = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conic(pub [f64; 6]);

impl Conic {
    /// The algebraic value at a point.
    pub fn value(&self, x: f64, y: f64) -> f64 {
        let [a, b, c, d, e, f] = self.0;
        a * x * x + b * x * y + c * y * y + d * x + e * y + f
    }

    /// The Sampson distance of a point (first-order geometric distance), px.
    pub fn sampson(&self, x: f64, y: f64) -> f64 {
        let [a, b, c, d, e, _] = self.0;
        let gx = 2.0 * a * x + b * y + d;
        let gy = b * x + 2.0 * c * y + e;
        let g = (gx * gx + gy * gy).sqrt();
        if g < 1e-12 {
            return f64::INFINITY;
        }
        self.value(x, y).abs() / g
    }

    /// The geometric form, when the conic is a real ellipse.
    pub fn to_ellipse(&self) -> Option<Ellipse> {
        let [a, b, c, d, e, _] = self.0;
        let den = b * b - 4.0 * a * c;
        if den >= -1e-15 {
            return None;
        }
        let u = (2.0 * c * d - b * e) / den;
        let v = (2.0 * a * e - b * d) / den;
        let f0 = self.value(u, v);
        let q = Matrix2::new(a, b / 2.0, b / 2.0, c);
        let eig = q.symmetric_eigen();
        let (l1, l2) = (eig.eigenvalues[0], eig.eigenvalues[1]);
        // Semi-axes: sqrt(−f0/λ); both λ must have the sign opposite to f0.
        if l1 * f0 >= 0.0 || l2 * f0 >= 0.0 {
            return None;
        }
        let s1 = (-f0 / l1).sqrt();
        let s2 = (-f0 / l2).sqrt();
        let (major, minor, k) = if s1 >= s2 { (s1, s2, 0) } else { (s2, s1, 1) };
        let axis = eig.eigenvectors.column(k);
        // An axis has no sign: keep the angle in (−π/2, π/2].
        let mut angle = axis.y.atan2(axis.x);
        if angle > std::f64::consts::FRAC_PI_2 {
            angle -= std::f64::consts::PI;
        } else if angle <= -std::f64::consts::FRAC_PI_2 {
            angle += std::f64::consts::PI;
        }
        Some(Ellipse {
            u,
            v,
            major: 2.0 * major,
            minor: 2.0 * minor,
            angle,
        })
    }
}

impl Ellipse {
    /// The symmetric conic matrix `C`: `[x y 1] C [x y 1]ᵀ` is 0 on the ellipse, negative
    /// inside.
    pub fn matrix(&self) -> Matrix3<f64> {
        let (a, b) = (self.major / 2.0, self.minor / 2.0);
        let (sn, cs) = self.angle.sin_cos();
        let (ia, ib) = (1.0 / (a * a), 1.0 / (b * b));
        let qa = cs * cs * ia + sn * sn * ib;
        let qb = cs * sn * (ia - ib);
        let qc = sn * sn * ia + cs * cs * ib;
        let (u, v) = (self.u, self.v);
        let d = -(qa * u + qb * v);
        let e = -(qb * u + qc * v);
        let f = qa * u * u + 2.0 * qb * u * v + qc * v * v - 1.0;
        Matrix3::new(qa, qb, d, qb, qc, e, d, e, f)
    }

    /// The conic coefficients of [`Ellipse::matrix`].
    pub fn conic(&self) -> Conic {
        let m = self.matrix();
        Conic([
            m[(0, 0)],
            2.0 * m[(0, 1)],
            m[(1, 1)],
            2.0 * m[(0, 2)],
            2.0 * m[(1, 2)],
            m[(2, 2)],
        ])
    }

    /// ρ = B/A.
    pub fn ratio(&self) -> f64 {
        self.minor / self.major
    }

    /// The point at parametric angle `t`.
    pub fn point(&self, t: f64) -> (f64, f64) {
        let (ca, sa) = (self.angle.cos(), self.angle.sin());
        let (x, y) = (self.major / 2.0 * t.cos(), self.minor / 2.0 * t.sin());
        (self.u + ca * x - sa * y, self.v + sa * x + ca * y)
    }

    /// Whether a point lies inside.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (ca, sa) = (self.angle.cos(), self.angle.sin());
        let (dx, dy) = (x - self.u, y - self.v);
        let (p, q) = (ca * dx + sa * dy, -sa * dx + ca * dy);
        (p / (self.major / 2.0)).powi(2) + (q / (self.minor / 2.0)).powi(2) <= 1.0
    }

    /// The parametric angle of the point nearest (approximately) to `(x, y)`.
    pub fn parameter(&self, x: f64, y: f64) -> f64 {
        let (ca, sa) = (self.angle.cos(), self.angle.sin());
        let (dx, dy) = (x - self.u, y - self.v);
        let (p, q) = (ca * dx + sa * dy, -sa * dx + ca * dy);
        (q / (self.minor / 2.0)).atan2(p / (self.major / 2.0))
    }
}

/// A real eigenvector of a 3 × 3 matrix for eigenvalue `lambda`: the largest cross product of
/// two rows of `M − λI`.
fn eigenvector(m: &Matrix3<f64>, lambda: f64) -> Vector3<f64> {
    let a = m - Matrix3::identity() * lambda;
    let rows = [
        a.row(0).transpose(),
        a.row(1).transpose(),
        a.row(2).transpose(),
    ];
    let candidates = [
        rows[0].cross(&rows[1]),
        rows[0].cross(&rows[2]),
        rows[1].cross(&rows[2]),
    ];
    candidates
        .into_iter()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))
        .unwrap_or_else(Vector3::zeros)
}

/// Fits an ellipse to points by direct least squares (Halíř–Flusser), after centring and
/// scaling the points for conditioning. `None` for fewer than 6 points or a degenerate fit.
pub fn fit_ellipse(points: &[(f64, f64)]) -> Option<(Ellipse, Conic)> {
    if points.len() < 6 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let scale = (points
        .iter()
        .map(|p| (p.0 - mx).hypot(p.1 - my))
        .sum::<f64>()
        / n)
        .max(1e-9);
    let mut s1 = Matrix3::zeros();
    let mut s2 = Matrix3::zeros();
    let mut s3 = Matrix3::zeros();
    for p in points {
        let (x, y) = ((p.0 - mx) / scale, (p.1 - my) / scale);
        let d1 = Vector3::new(x * x, x * y, y * y);
        let d2 = Vector3::new(x, y, 1.0);
        s1 += d1 * d1.transpose();
        s2 += d1 * d2.transpose();
        s3 += d2 * d2.transpose();
    }
    let t = -s3.try_inverse()? * s2.transpose();
    let m = s1 + s2 * t;
    // Premultiply by the inverse of the constraint matrix C1 = [[0, 0, 2], [0, −1, 0], [2, 0, 0]].
    let m = Matrix3::from_rows(&[m.row(2) / 2.0, -m.row(1), m.row(0) / 2.0]);
    let schur = m.schur();
    let eigenvalues = schur.complex_eigenvalues();
    let mut best: Option<Vector3<f64>> = None;
    for lambda in eigenvalues
        .iter()
        .filter(|l| l.im.abs() < 1e-9)
        .map(|l| l.re)
    {
        let v = eigenvector(&m, lambda);
        if 4.0 * v[0] * v[2] - v[1] * v[1] > 0.0 {
            best = Some(v);
        }
    }
    let a1 = best?;
    let a2 = t * a1;
    // Undo the normalization: x = (X − mx)/s, y = (Y − my)/s.
    let [a, b, c] = [a1[0], a1[1], a1[2]];
    let [d, e, f] = [a2[0], a2[1], a2[2]];
    let s = scale;
    let (a, b, c, d, e) = (a / (s * s), b / (s * s), c / (s * s), d / s, e / s);
    let conic = Conic([
        a,
        b,
        c,
        d - 2.0 * a * mx - b * my,
        e - 2.0 * c * my - b * mx,
        a * mx * mx + b * mx * my + c * my * my - d * mx - e * my + f,
    ]);
    conic.to_ellipse().map(|el| (el, conic))
}

/// Shapes the perception tests share, on a 100 × 100 px crop.
#[cfg(test)]
pub(super) mod test_shapes {
    use image::{GrayImage, Luma};

    use super::Ellipse;

    /// A circle of `radius` px about (50, 50).
    pub fn circle(radius: f64) -> Ellipse {
        Ellipse {
            u: 50.0,
            v: 50.0,
            major: 2.0 * radius,
            minor: 2.0 * radius,
            angle: 0.0,
        }
    }

    /// A mask: the disk of `radius` px about `centre`.
    pub fn disk(centre: (f64, f64), radius: f64) -> GrayImage {
        GrayImage::from_fn(100, 100, |x, y| {
            let r = (f64::from(x) - centre.0).hypot(f64::from(y) - centre.1);
            Luma([if r < radius { 255 } else { 0 }])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_fit_recovers_a_known_ellipse_from_noisy_points() {
        let truth = Ellipse {
            u: 320.0,
            v: 240.0,
            major: 120.0,
            minor: 70.0,
            angle: 0.6,
        };
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
        let points: Vec<(f64, f64)> = (0..400)
            .map(|k| {
                let (x, y) = truth.point(f64::from(k) * 0.0157);
                (
                    x + rng.random_range(-0.7..0.7),
                    y + rng.random_range(-0.7..0.7),
                )
            })
            .collect();
        let (e, conic) = fit_ellipse(&points).expect("an ellipse");
        assert!(
            (e.u - truth.u).abs() < 0.2 && (e.v - truth.v).abs() < 0.2,
            "{e:?}"
        );
        assert!(
            (e.major - truth.major).abs() < 0.5 && (e.minor - truth.minor).abs() < 0.5,
            "{e:?}"
        );
        assert!((e.angle - truth.angle).abs() < 0.01, "{e:?}");
        let mean = points.iter().map(|p| conic.sampson(p.0, p.1)).sum::<f64>() / 400.0;
        assert!(mean < 0.5, "{mean}");
    }

    #[test]
    fn a_partial_arc_still_gives_the_ellipse() {
        let truth = Ellipse {
            u: 100.0,
            v: 80.0,
            major: 60.0,
            minor: 40.0,
            angle: -0.3,
        };
        let points: Vec<(f64, f64)> = (0..100).map(|k| truth.point(f64::from(k) * 0.03)).collect();
        let (e, _) = fit_ellipse(&points).expect("an ellipse");
        assert!(
            (e.major - 60.0).abs() < 1e-6 && (e.minor - 40.0).abs() < 1e-6,
            "{e:?}"
        );
    }

    #[test]
    fn degenerate_inputs_give_nothing() {
        assert!(fit_ellipse(&[(0.0, 0.0); 3]).is_none());
        let line: Vec<(f64, f64)> = (0..20)
            .map(|k| (f64::from(k), 2.0 * f64::from(k)))
            .collect();
        assert!(fit_ellipse(&line).is_none());
    }
}

//! The chart on a cavity's bottom and its frame: Landolt C's with the standard proportions
//! (outer diameter 5 × gap, stroke = gap, a straight gap of the stroke's width), placed in the
//! chart frame — `up` is a reference direction projected onto the bottom, `right = a × up`,
//! so a viewer looking into the cavity sees `up` at the top and `right` to the right.

use nalgebra::{Unit, Vector3};
use rand::{RngExt, SeedableRng, rngs::Xoshiro256PlusPlus};

use crate::settings::Direction;

/// One Landolt C on the bottom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Optotype {
    /// Gap and stroke width, m.
    pub gap: f64,
    /// Direction of the gap, rad, counter-clockwise from the chart's `right`.
    pub angle: f64,
    /// Centre `[right, up]` from the bottom's centre, m.
    pub centre: [f64; 2],
}

impl Optotype {
    /// Outer radius, m.
    pub fn outer_radius(&self) -> f64 {
        2.5 * self.gap
    }

    /// Inner radius, m.
    pub fn inner_radius(&self) -> f64 {
        1.5 * self.gap
    }

    /// Whether chart point `(x, y)` (m) is on this C's ink.
    pub fn on_ink(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - self.centre[0], y - self.centre[1]);
        let r2 = dx * dx + dy * dy;
        if r2 < self.inner_radius().powi(2) || r2 > self.outer_radius().powi(2) {
            return false;
        }
        let (sin, cos) = self.angle.sin_cos();
        let along = dx * cos + dy * sin;
        let across = -dx * sin + dy * cos;
        along <= 0.0 || across.abs() >= self.gap / 2.0
    }

    /// Whether the ink's edge may pass within `margin` (m) of chart point `(x, y)`: the two
    /// circles, and the gap's straight sides (a superset of the points that near).
    pub fn near_edge(&self, x: f64, y: f64, margin: f64) -> bool {
        let (dx, dy) = (x - self.centre[0], y - self.centre[1]);
        let (inner, outer) = (self.inner_radius(), self.outer_radius());
        let r2 = dx * dx + dy * dy;
        if r2 > (outer + margin).powi(2) || (inner > margin && r2 < (inner - margin).powi(2)) {
            return false;
        }
        let r = r2.sqrt();
        if (r - inner).abs() <= margin || (r - outer).abs() <= margin {
            return true;
        }
        let (sin, cos) = self.angle.sin_cos();
        let along = dx * cos + dy * sin;
        let across = -dx * sin + dy * cos;
        along >= -margin && (across.abs() - self.gap / 2.0).abs() <= margin
    }

    /// The named direction of the gap, when the angle is one of the eight.
    pub fn direction(&self) -> Direction {
        Direction::nearest(self.angle)
    }
}

/// The optotypes of one bottom.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chart {
    /// The C's, in the order the spec gives them.
    pub optotypes: Vec<Optotype>,
}

impl Chart {
    /// Whether chart point `(x, y)` (m) is on any C's ink.
    pub fn on_ink(&self, x: f64, y: f64) -> bool {
        self.optotypes.iter().any(|o| o.on_ink(x, y))
    }

    /// Whether any C's edge may pass within `margin` (m) of chart point `(x, y)`.
    pub fn near_edge(&self, x: f64, y: f64, margin: f64) -> bool {
        self.optotypes.iter().any(|o| o.near_edge(x, y, margin))
    }

    /// One C of gap `gap` (m) at the centre, its gap at `angle` (rad).
    pub fn single(gap: f64, angle: f64) -> Self {
        Self {
            optotypes: vec![Optotype {
                gap,
                angle,
                centre: [0.0, 0.0],
            }],
        }
    }

    /// Places `(gap m, angle rad, centre)` optotypes: those without a centre all at the
    /// bottom's centre when `concentric`, else side by side ([`row`]).
    pub fn placed(items: &[(f64, f64, Option<[f64; 2]>)], concentric: bool) -> Self {
        let free: Vec<f64> = items
            .iter()
            .filter(|(_, _, c)| c.is_none())
            .map(|(g, _, _)| *g)
            .collect();
        let mut centres = if concentric {
            vec![[0.0, 0.0]; free.len()]
        } else {
            row(&free)
        }
        .into_iter();
        let optotypes = items
            .iter()
            .map(|&(gap, angle, centre)| Optotype {
                gap,
                angle,
                centre: centre.unwrap_or_else(|| centres.next().unwrap_or_default()),
            })
            .collect();
        Self { optotypes }
    }

    /// The chart a simulation draws when the spec gives none: C's of 3, 2, 1 and 0.5 mm gap (scaled
    /// with the bottom's radius from a 25 mm one) in a row, each gap's direction drawn from
    /// `seed`.
    pub fn seeded_default(seed: u64, bottom_radius: f64) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let scale = bottom_radius / 0.025;
        let items: Vec<_> = [3e-3, 2e-3, 1e-3, 0.5e-3]
            .iter()
            .map(|g| {
                let gap = (g * scale * 1e4).round() / 1e4;
                let k = rng.random_range(0..8_u8);
                (gap, f64::from(k) * std::f64::consts::FRAC_PI_4, None)
            })
            .collect();
        Self::placed(&items, false)
    }

    /// Why this chart cannot be drawn on a bottom of radius `bottom_radius`: an optotype
    /// beyond the bottom's edge, or two that overlap.
    pub fn misfit(&self, bottom_radius: f64) -> Option<String> {
        for (i, o) in self.optotypes.iter().enumerate() {
            let reach = o.centre[0].hypot(o.centre[1]) + o.outer_radius();
            if reach > bottom_radius + 1e-12 {
                return Some(format!(
                    "optotype {i} reaches {:.1} mm from the bottom's centre, beyond its radius of {:.1} mm",
                    reach * 1e3,
                    bottom_radius * 1e3
                ));
            }
            for (j, p) in self.optotypes.iter().enumerate().skip(i + 1) {
                let d = (o.centre[0] - p.centre[0]).hypot(o.centre[1] - p.centre[1]);
                let (small, big) = if o.gap < p.gap { (o, p) } else { (p, o) };
                let apart = d >= o.outer_radius() + p.outer_radius();
                let nested = d + small.outer_radius() <= big.inner_radius();
                if !apart && !nested {
                    return Some(format!("optotypes {i} and {j} overlap"));
                }
            }
        }
        None
    }
}

/// Centres of C's of gaps `gaps` side by side, left to right, the row centred on the bottom,
/// an edge-to-edge spacing of the larger neighbour's gap (at least 2 mm).
fn row(gaps: &[f64]) -> Vec<[f64; 2]> {
    let spacing = |a: f64, b: f64| a.max(b).max(2e-3);
    let mut x = 0.0;
    let mut centres = Vec::with_capacity(gaps.len());
    for (i, g) in gaps.iter().enumerate() {
        if i > 0 {
            x += spacing(gaps[i - 1], *g);
        }
        centres.push(x + 2.5 * g);
        x += 5.0 * g;
    }
    centres.iter().map(|c| [c - x / 2.0, 0.0]).collect()
}

/// The chart frame's `(right, up)` on a bottom of axis `axis`, from a reference direction
/// (same frame); `None` when the reference is along the axis.
pub fn chart_axes(
    axis: &Unit<Vector3<f64>>,
    reference: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let a = axis.into_inner();
    let up = reference - a * reference.dot(&a);
    let norm = up.norm();
    (norm > 1e-6).then(|| {
        let up = up / norm;
        (a.cross(&up), up)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_c_has_ink_on_its_ring_but_not_in_its_gap() {
        let c = Optotype {
            gap: 2e-3,
            angle: std::f64::consts::FRAC_PI_2,
            centre: [0.0, 0.0],
        };
        assert!(c.on_ink(0.0, -4e-3), "the ring opposite the gap");
        assert!(c.on_ink(4e-3, 0.0));
        assert!(!c.on_ink(0.0, 4e-3), "the gap, up");
        assert!(
            !c.on_ink(0.0, 0.0) && !c.on_ink(6e-3, 0.0),
            "inside and outside the ring"
        );
        assert!(
            c.on_ink(1.1e-3, 4e-3),
            "beside the gap: its width is the stroke's"
        );
    }

    #[test]
    fn a_row_is_centred_and_fits_a_25_mm_bottom() {
        let chart = Chart::seeded_default(1, 0.025);
        let xs: Vec<f64> = chart.optotypes.iter().map(|o| o.centre[0]).collect();
        let left = xs[0] - 7.5e-3;
        let right = xs[3] + 1.25e-3;
        assert!((left + right).abs() < 1e-12, "{xs:?}");
        assert!(
            (right - left - 39.5e-3).abs() < 1e-12,
            "15 + 3 + 10 + 2 + 5 + 2 + 2.5 mm"
        );
        assert_eq!(chart.misfit(0.025), None);
        assert!(chart.misfit(0.015).is_some());
    }

    #[test]
    fn overlapping_c_s_are_a_misfit_and_nested_ones_are_not() {
        let at = |gap, x| (gap, 0.0, Some([x, 0.0]));
        let nested = Chart::placed(&[at(4e-3, 0.0), at(2e-3, 0.0)], false);
        assert_eq!(nested.misfit(0.025), None);
        let overlap = Chart::placed(&[at(4e-3, 0.0), at(2e-3, 5e-3)], false);
        assert!(overlap.misfit(0.025).unwrap().contains("overlap"));
    }

    #[test]
    fn right_is_axis_cross_up() {
        let axis = Unit::new_normalize(Vector3::new(1.0, 0.0, 0.0));
        let (right, up) = chart_axes(&axis, &Vector3::z()).unwrap();
        assert!((up - Vector3::z()).norm() < 1e-12);
        // Looking along +x with z up, +y is to the left.
        assert!((right + Vector3::y()).norm() < 1e-12);
        assert!(chart_axes(&axis, &Vector3::x()).is_none());
    }
}

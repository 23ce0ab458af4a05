//! A target's chart: the truth's, else a default seeded by the target's id, checked to fit the
//! bottom; and the chart frame's reference direction in the base frame.

use nalgebra::{Unit, Vector3};

use crate::dsl::{ChartSpec, ErrorKind, Layout};
use crate::observe::Chart;
use crate::robot::Iso;

use super::checks::Checker;

/// Beyond this angle from vertical the chart's up is the world's up; within it, world +x.
const VERTICAL_RAD: f64 = 8.0 * std::f64::consts::PI / 180.0;

/// The chart of target `id`: `spec`'s when given (checked against the bottom's radius), else
/// the seeded default.
pub(super) fn chart(
    check: &mut Checker<'_>,
    at: &str,
    id: &str,
    spec: Option<&ChartSpec>,
    bottom_radius: f64,
) -> Option<Chart> {
    let Some(spec) = spec else {
        return Some(Chart::seeded_default(stable_seed(id), bottom_radius));
    };
    let mut ok = true;
    let items: Vec<_> = spec
        .landolt
        .iter()
        .enumerate()
        .map(|(i, o)| {
            ok &= check.positive(&format!("{at}/landolt/{i}/gap"), o.gap.si(), "the gap");
            let centre = o.centre.map(|c| c.map(|v| v.si()));
            (o.gap.si(), o.orientation.angle(), centre)
        })
        .collect();
    if !ok {
        return None;
    }
    let chart = Chart::placed(&items, spec.layout == Layout::Concentric);
    if let Some(why) = chart.misfit(bottom_radius) {
        check.error(
            ErrorKind::OutOfRange,
            &format!("{at}/landolt"),
            why,
            "optotypes inside the bottom, none overlapping (outer diameter 5 × gap)",
        );
        return None;
    }
    Some(chart)
}

/// The chart frame's reference direction in the base frame: `given` (world frame), else world
/// up, or world +x when the cavity's axis (base frame, when known) is near vertical.
pub(super) fn chart_up(
    check: &mut Checker<'_>,
    at: &str,
    given: Option<[f64; 3]>,
    axis: Option<&Unit<Vector3<f64>>>,
    world_from_base: &Iso,
) -> Option<Vector3<f64>> {
    let base_from_world = world_from_base.inverse().rotation;
    let reference = match given {
        Some(v) => {
            let v = Vector3::from(v);
            if !v.norm().is_finite() || v.norm() < 1e-9 {
                check.error(
                    ErrorKind::ZeroAxis,
                    at,
                    "the chart's up has zero length",
                    "a non-zero direction in the world frame, e.g. [0, 0, 1]",
                );
                return None;
            }
            base_from_world * v.normalize()
        }
        None => {
            let up = base_from_world * Vector3::z();
            match axis {
                Some(a) if a.dot(&up).abs() > VERTICAL_RAD.cos() => base_from_world * Vector3::x(),
                _ => up,
            }
        }
    };
    if let Some(a) = axis
        && a.dot(&reference).abs() > (1.0_f64.to_radians()).cos()
    {
        check.error(
            ErrorKind::OutOfRange,
            at,
            "the chart's up is along the cavity's axis: it gives no direction on the bottom",
            "a direction at least 1° off the axis",
        );
        return None;
    }
    Some(reference)
}

/// A seed from a target's id (FNV-1a): the same id draws the same default chart in every
/// mission, whatever its other seeds.
fn stable_seed(id: &str) -> u64 {
    id.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

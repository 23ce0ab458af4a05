//! Masks for a capture that came with the image alone, as a real camera gives: the runner
//! segments the image with `perception.segmenter` (§III-C's semantic stage) and gives each
//! target the pipe whose opening is nearest where the target is expected, one pipe per
//! target, none farther than the target's tolerance.

use image::GrayImage;
use nalgebra::{Point3, Vector3};

use crate::dispatch::CaptureResult;
use crate::mission::{Expected, Mission};
use crate::observe::camera_fk;
use crate::report::PipeMatch;

/// The tolerance of a target expected where an earlier estimate put it (a second look).
pub(super) const NEAR_ESTIMATE_M: f64 = 0.04;

/// A target whose masks the capture should carry, and where it is expected.
pub(super) struct Wanted<'a> {
    pub(super) id: &'a str,
    pub(super) expected: Option<Expected>,
}

/// The centroid of a mask's pixels, px; `None` when it is empty.
fn centroid(mask: &GrayImage) -> Option<[f64; 2]> {
    let (mut n, mut x, mut y) = (0u64, 0u64, 0u64);
    for (px, py, p) in mask.enumerate_pixels() {
        if p[0] > 0 {
            (n, x, y) = (n + 1, x + u64::from(px), y + u64::from(py));
        }
    }
    (n > 0).then(|| [x as f64 / n as f64 + 0.5, y as f64 / n as f64 + 0.5])
}

fn area(mask: &GrayImage) -> usize {
    mask.pixels().filter(|p| p[0] > 0).count()
}

/// Segments `capture`'s image when it lacks the masks of some of `wanted` and adds the masks
/// of the pipe each of those is given; returns how each was matched. Nothing happens when
/// the capture has every mask, or the mission has no segmenter (perception then fails for
/// want of masks); an image that does not decode is left for perception to report.
///
/// A target with an `expected` opening gets the pipe whose opening centre is nearest its
/// projection, within its tolerance at the expected depth; pairs are taken nearest first, so
/// no two targets share a pipe. The one target of an image with no `expected` gets the pipe
/// with the largest opening; several such targets cannot be told apart and get none.
pub(super) fn segment_capture(
    mission: &Mission,
    capture: &mut CaptureResult,
    wanted: &[Wanted<'_>],
) -> Vec<PipeMatch> {
    let missing: Vec<&Wanted<'_>> = (wanted.iter())
        .filter(|w| !capture.masks.iter().any(|m| m.target_id == w.id))
        .collect();
    let (Some(segmenter), false) = (&mission.segmenter, missing.is_empty()) else {
        return Vec::new();
    };
    let Ok(rgb) = capture.image() else {
        return Vec::new();
    };
    let unmatched = |w: &Wanted<'_>, pipes: usize, note: String| PipeMatch {
        target_id: w.id.to_owned(),
        pipes,
        pipe: None,
        expected_px: None,
        offset_m: None,
        note,
    };
    let pipes = match segmenter.segment(&rgb) {
        Ok(pipes) => pipes,
        Err(e) => {
            let why = format!("the segmenter failed on the image: {e}");
            return missing
                .iter()
                .map(|w| unmatched(w, 0, why.clone()))
                .collect();
        }
    };
    let robot = &mission.robot;
    let camera = camera_fk(&robot.chain, &capture.joints_rad, &robot.tip_from_camera);
    let k = &robot.intrinsics;
    let centres: Vec<Option<[f64; 2]>> = pipes.iter().map(|p| centroid(&p.opening)).collect();
    // Per missing target: its projection (px) and metres per pixel there.
    let projected: Vec<Option<([f64; 2], f64)>> = (missing.iter())
        .map(|w| {
            let e = w.expected?;
            let p = camera.inverse_transform_point(&Point3::from(e.opening));
            (p.z > 1e-6).then(|| {
                let px = [k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy];
                (px, p.z / k.fx)
            })
        })
        .collect();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, (w, at)) in missing.iter().zip(&projected).enumerate() {
        let (Some(e), Some((px, scale))) = (w.expected, at) else {
            continue;
        };
        for (j, c) in centres.iter().enumerate() {
            if let Some(c) = c {
                let offset = (c[0] - px[0]).hypot(c[1] - px[1]) * scale;
                if offset <= e.within {
                    pairs.push((offset, i, j));
                }
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let mut given: Vec<Option<(usize, Option<f64>)>> = vec![None; missing.len()];
    let mut taken = vec![false; pipes.len()];
    for (offset, i, j) in pairs {
        if given[i].is_none() && !taken[j] {
            (given[i], taken[j]) = (Some((j, Some(offset))), true);
        }
    }
    let open: Vec<usize> = (0..missing.len())
        .filter(|&i| missing[i].expected.is_none())
        .collect();
    if let [only] = open[..]
        && missing.len() == 1
    {
        let largest = (0..pipes.len())
            .filter(|&j| !taken[j])
            .max_by_key(|&j| (area(&pipes[j].opening), std::cmp::Reverse(j)));
        given[only] = largest.map(|j| (j, None));
    }
    let mut matches = Vec::with_capacity(missing.len());
    for (i, w) in missing.iter().enumerate() {
        let expected_px = projected[i].map(|(px, _)| px);
        let note = match (given[i], w.expected) {
            (Some((j, Some(offset))), _) => format!(
                "pipe {} of {}: its opening {:.0} mm from where `{}` is expected",
                j + 1,
                pipes.len(),
                offset * 1e3,
                w.id
            ),
            (Some((j, None)), _) => format!(
                "pipe {} of {}: the largest opening (no `expected` opening given)",
                j + 1,
                pipes.len()
            ),
            (None, Some(_)) if projected[i].is_none() => format!(
                "the expected opening of `{}` is behind the camera ({} pipes found)",
                w.id,
                pipes.len()
            ),
            (None, Some(e)) => format!(
                "no pipe's opening within {:.0} mm of where `{}` is expected ({} pipes found)",
                e.within * 1e3,
                w.id,
                pipes.len()
            ),
            (None, None) => format!(
                "{} pipes found, and `{}` has no `expected` opening to tell them apart",
                pipes.len(),
                w.id
            ),
        };
        if let Some((j, _)) = given[i] {
            capture.add_masks(w.id, &pipes[j].body, &pipes[j].opening);
        }
        matches.push(PipeMatch {
            target_id: w.id.to_owned(),
            pipes: pipes.len(),
            pipe: given[i].map(|(j, _)| j + 1),
            expected_px,
            offset_m: given[i].and_then(|(_, offset)| offset),
            note,
        });
    }
    matches
}

/// Where a target is expected at a second look: where the estimate the view was solved for
/// put it.
pub(super) fn near(opening: Vector3<f64>, within: Option<f64>) -> Expected {
    Expected {
        opening,
        within: within.unwrap_or(NEAR_ESTIMATE_M),
    }
}

//! The real images on the report page: per target the survey image cropped to the opening (and
//! the captures set aside for a more confident one), the first view's (second look), and the
//! image at the executed state, each with what the robot made of it drawn over it — the estimated rim ellipse, the opening centre and the axis toward
//! the bottom; on the final image the target the view was verified for, projected through the
//! measured joint state. Images are `<img>` elements with the report-relative paths the report
//! records; an SVG of the same pixel coordinates lies over each.

use std::fmt::Write;

use nalgebra::{Point3, Vector3};

use super::perception::PerceptionRecord;
use super::svg::escape;
use super::types::{Report, TargetReport};
use crate::observe::camera_fk;
use crate::robot::{Chain, Intrinsics, Iso};

/// Width of each figure on the page, px.
const WIDTH: f64 = 340.0;

/// A crop of an image and what to draw over it, in image pixels.
struct Photo<'a> {
    src: &'a str,
    caption: String,
    /// x, y, width, height of the crop.
    crop: [f64; 4],
    /// SVG elements in image pixels.
    overlay: String,
}

/// The figures of `t`'s images, or nothing when it has none.
pub fn photos(page: &mut String, report: &Report, t: &TargetReport, chain: Option<&Chain>) {
    let k = &report.robot.camera;
    let mut figures = Vec::new();
    // Captures set aside for a more confident one (retry postures), then the one kept.
    for aside in t
        .perception_set_aside
        .iter()
        .filter(|p| !p.images[0].is_empty())
    {
        let what = format!("set aside ({})", aside.posture);
        figures.push(estimate_photo(aside, k, t.cavity.length_m, true, &what));
    }
    if let Some(survey) = t.perception.as_ref().filter(|p| !p.images[0].is_empty()) {
        let what = match t.perception_set_aside.is_empty() {
            true => "survey".to_owned(),
            false => format!("captured again ({})", survey.posture),
        };
        figures.push(estimate_photo(survey, k, t.cavity.length_m, true, &what));
    }
    if let Some(look) = &t.second_look
        && !look.perception.images[0].is_empty()
    {
        figures.push(estimate_photo(
            &look.perception,
            k,
            t.cavity.length_m,
            false,
            "first view (second look)",
        ));
    }
    let final_view = t.executed.as_ref().map(|e| &e.achieved_joints_rad);
    if let (Some(src), Some(q), Some(chain)) = (&t.final_image, final_view, chain) {
        let camera = camera_fk(chain, q, &report.robot.tip_from_camera.to_iso());
        figures.push(Photo {
            src,
            caption:
                "at the executed state: the verified target projected through the measured joints"
                    .to_owned(),
            crop: [0.0, 0.0, f64::from(k.width), f64::from(k.height)],
            overlay: projected_target(t, &camera, k),
        });
    }
    if figures.is_empty() && t.reading.is_none() {
        return;
    }
    page.push_str("<div class=views>");
    for f in &figures {
        figure(page, f, k);
    }
    if let Some(r) = t.reading.as_ref().filter(|r| !r.rectified.is_empty()) {
        bottom_figure(page, r, t.cavity.inner_radius_m);
    }
    page.push_str("</div>");
}

/// The rectified bottom with a circle around each optotype found: green when read (with a
/// truth: correctly), red when read confidently wrong, grey when unreadable.
fn bottom_figure(page: &mut String, r: &super::reading::ReadingRecord, radius: f64) {
    let side = (2.0 * radius / r.metres_per_px).ceil();
    let half = side / 2.0;
    let mut overlay = String::new();
    for o in &r.optotypes {
        let wrong = r.truth.as_ref().is_some_and(|g| {
            g.optotypes.iter().any(|t| {
                t.status == crate::read::ReadStatus::Wrong
                    && (t.centre_m[0] - o.centre_m[0]).hypot(t.centre_m[1] - o.centre_m[1])
                        < 1.25 * t.gap_m
            })
        });
        let colour = match (o.readable, wrong) {
            (_, true) => "#e0322d",
            (true, false) => "#2fbf4a",
            (false, false) => "#9a9a9a",
        };
        let _ = write!(
            overlay,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\" fill=none stroke=\"{colour}\" stroke-width=\"{:.1}\"/>",
            o.centre_m[0] / r.metres_per_px + half,
            half - o.centre_m[1] / r.metres_per_px,
            3.0 * o.gap_m / r.metres_per_px,
            side / 150.0,
        );
    }
    let _ = write!(
        page,
        "<figure style=\"width:{WIDTH:.0}px\"><div class=photo style=\"width:{WIDTH:.0}px;height:{WIDTH:.0}px\">\
         <img src=\"{src}\" alt=\"the rectified bottom\" style=\"left:0;top:0;width:{WIDTH:.0}px\">\
         <svg viewBox=\"0 0 {side:.0} {side:.0}\" width=\"{WIDTH:.0}\" height=\"{WIDTH:.0}\">{overlay}</svg></div>\
         <figcaption>the bottom, rectified (chart frame, up at the top): {caption}</figcaption></figure>",
        src = escape(&r.rectified),
        caption = escape(&r.summary()),
    );
}

fn figure(page: &mut String, f: &Photo<'_>, k: &Intrinsics) {
    let [x, y, w, h] = f.crop;
    let s = WIDTH / w;
    let _ = write!(
        page,
        "<figure style=\"width:{dw:.0}px\"><div class=photo style=\"width:{dw:.0}px;height:{dh:.0}px\">\
         <img src=\"{src}\" alt=\"{alt}\" style=\"left:{l:.1}px;top:{t:.1}px;width:{iw:.1}px\">\
         <svg viewBox=\"{x:.1} {y:.1} {w:.1} {h:.1}\" width=\"{dw:.0}\" height=\"{dh:.0}\">{overlay}</svg></div>\
         <figcaption>{caption}</figcaption></figure>",
        dw = WIDTH,
        dh = h * s,
        src = escape(f.src),
        alt = escape(&f.caption),
        l = -x * s,
        t = -y * s,
        iw = f64::from(k.width) * s,
        overlay = f.overlay,
        caption = escape(&f.caption),
    );
}

/// The estimate of `record` over its image; `crop` cuts to three ellipse diameters about it.
fn estimate_photo<'a>(
    record: &'a PerceptionRecord,
    k: &Intrinsics,
    length: f64,
    crop: bool,
    what: &str,
) -> Photo<'a> {
    let full = [0.0, 0.0, f64::from(k.width), f64::from(k.height)];
    // Masks the runner found in an image sent alone: which pipe, and why.
    let segmented = (record.segmented.as_ref()).map_or(String::new(), |m| {
        format!("; masks from the runner's segmenter, {}", m.note)
    });
    let Some(e) = &record.estimate else {
        return Photo {
            src: &record.images[0],
            caption: format!("{what}: no estimate{segmented}"),
            crop: full,
            overlay: String::new(),
        };
    };
    let el = &e.ellipse;
    let mut overlay = format!(
        "<ellipse cx=\"{:.2}\" cy=\"{:.2}\" rx=\"{:.2}\" ry=\"{:.2}\" transform=\"rotate({:.3} {:.2} {:.2})\" fill=none stroke=\"#ffd400\" stroke-width=\"{sw:.2}\"/>",
        el.u,
        el.v,
        el.major / 2.0,
        el.minor / 2.0,
        el.angle.to_degrees(),
        el.u,
        el.v,
        sw = (el.major / 80.0).max(0.8),
    );
    let opening = Vector3::from(e.opening_camera_m);
    let bottom = opening + Vector3::from(e.axis_camera) * length;
    marks(&mut overlay, k, &opening, &bottom, el.major / 60.0);
    let crop = if crop {
        let side = (3.0 * el.major).max(48.0);
        let h = side * f64::from(k.height) / f64::from(k.width);
        [el.u - side / 2.0, el.v - h / 2.0, side, h]
    } else {
        full
    };
    Photo {
        src: &record.images[0],
        caption: format!(
            "{what}: estimated rim (yellow), opening centre and axis to the bottom (cyan), confidence {:.2}{segmented}",
            e.confidence
        ),
        crop,
        overlay,
    }
}

/// The rim circle of `t.target_base`, its centre and its axis, seen by `camera`.
fn projected_target(t: &TargetReport, camera: &Iso, k: &Intrinsics) -> String {
    let from_base = camera.inverse();
    let into = |p: Vector3<f64>| from_base.transform_point(&Point3::from(p)).coords;
    let opening = Vector3::from(t.target_base.opening_m);
    let axis = Vector3::from(t.target_base.axis).normalize();
    let (u, v) = crate::observe::orthonormal_pair(&axis);
    let r = t.cavity.inner_radius_m;
    let points: Vec<String> = (0..=48)
        .filter_map(|i| {
            let a = f64::from(i) / 48.0 * std::f64::consts::TAU;
            k.project(&into(opening + (u * a.cos() + v * a.sin()) * r))
        })
        .map(|(x, y)| format!("{x:.1},{y:.1}"))
        .collect();
    let mut overlay = format!(
        "<polyline points=\"{}\" fill=none stroke=\"#ffd400\" stroke-width=\"2\"/>",
        points.join(" ")
    );
    let bottom = opening + axis * t.cavity.length_m;
    marks(&mut overlay, k, &into(opening), &into(bottom), 4.0);
    overlay
}

/// The centre dot and the axis line from `opening` to `bottom` (camera frame).
fn marks(
    overlay: &mut String,
    k: &Intrinsics,
    opening: &Vector3<f64>,
    bottom: &Vector3<f64>,
    size: f64,
) {
    let size = size.max(1.0);
    if let Some((x, y)) = k.project(opening) {
        let _ = write!(
            overlay,
            "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"{size:.2}\" fill=\"#00e5ff\"/>"
        );
        if let Some((bx, by)) = k.project(bottom) {
            let _ = write!(
                overlay,
                "<line x1=\"{x:.2}\" y1=\"{y:.2}\" x2=\"{bx:.2}\" y2=\"{by:.2}\" stroke=\"#00e5ff\" stroke-width=\"{:.2}\"/>",
                size / 2.0
            );
        }
    }
}

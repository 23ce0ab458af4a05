//! `report.html`: one page (inline SVG and CSS; the only files it loads are the report's own
//! images, by paths relative to the report folder) — per target the outcome, the constraint
//! values against their bounds, the scene at the inspection state in two orthographic views
//! with the camera frustum, the eye-in-hand view of the bottom showing which samples are
//! visible, and the captured images with the estimates over them ([`super::photos`]).

use std::fmt::Write;

use nalgebra::{Point3, Vector3};

use super::svg::{Projection, Svg, escape, wireframe};
use super::types::{Outcome, Report, TargetReport};
use crate::observe::{Target, camera_fk};
use crate::robot::{Chain, Intrinsics, Iso};
use crate::verify::bottom_samples;

const STYLE: &str = "body{font:14px/1.45 system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222}
h1{font-size:1.6em}h2{margin-top:2em;border-bottom:1px solid #ddd}table{border-collapse:collapse;margin:.6em 0}
td,th{padding:.2em .7em;border-bottom:1px solid #eee;text-align:right}td:first-child,th:first-child{text-align:left}
.badge{display:inline-block;padding:.1em .6em;border-radius:.8em;color:#fff;font-weight:600}
.success{background:#2a8a3e}.fail{background:#b3261e}.warn{background:#a66a00}
.views{display:flex;gap:1em;flex-wrap:wrap}.views figure{margin:0}figcaption{font-size:.85em;color:#555}
.bar{display:inline-block;height:.7em;background:#2a8a3e;vertical-align:middle}.bar.bad{background:#b3261e}
code{font-size:.9em}.muted{color:#777}
.photo{position:relative;overflow:hidden;background:#111}.photo img,.photo svg{position:absolute}.photo svg{left:0;top:0}";

fn badge(outcome: Outcome) -> String {
    let class = match outcome {
        Outcome::Success => "success",
        Outcome::VerificationFailed | Outcome::ExecutionFailed => "warn",
        _ => "fail",
    };
    format!("<span class=\"badge {class}\">{}</span>", outcome.name())
}

/// Renders the page. The robot is drawn from the URDF named in the report when it can be
/// loaded; otherwise the scene view shows the obstacles and camera only.
pub fn render_html(report: &Report) -> String {
    let chain = crate::robot::load_chain(
        std::path::Path::new(&report.robot.urdf),
        &report.robot.base_link,
        &report.robot.tip_link,
    )
    .ok();
    let mut page = String::new();
    let _ = write!(
        page,
        "<!doctype html><html lang=en><meta charset=utf-8><title>cylrun · {m}</title><style>{STYLE}</style><body>\
         <h1>{m}</h1><p>{d}</p><p class=muted>platform <b>{p}</b> · spec <code>{sp}</code> (sha256 {sha}…) · run {run} · cylrun {v}{partial}</p>",
        m = escape(&report.mission),
        d = escape(report.description.as_deref().unwrap_or("")),
        p = escape(&report.platform),
        sp = escape(&report.spec.path),
        sha = &report.spec.sha256.get(..12).unwrap_or(""),
        run = escape(&report.run_id),
        v = escape(&report.cylrun_version),
        partial = if report.complete {
            ""
        } else {
            " · <b>incomplete: the run is still going or stopped</b>"
        },
    );
    let _ = write!(
        page,
        "<p><b>{}/{}</b> targets verified in {:.2} s.</p><table><tr><th>target</th><th>outcome</th><th>e_axis °</th><th>e_lat mm</th><th>d_axial mm</th><th>visible %</th><th>time ms</th></tr>",
        report.summary.succeeded, report.summary.targets, report.summary.wall_s
    );
    for t in &report.targets {
        let v = t.verification.as_ref();
        let cell = |f: &dyn Fn(&crate::verify::Verification) -> f64| {
            v.map_or("–".to_owned(), |v| format!("{:.2}", f(v)))
        };
        let _ = write!(
            page,
            "<tr><td><a href=\"#{id}\">{id}</a></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td></tr>",
            badge(t.outcome),
            cell(&|v| v.axis_error_rad.to_degrees()),
            cell(&|v| v.lateral_error_m * 1e3),
            cell(&|v| v.axial_distance_m * 1e3),
            cell(&|v| v.visibility * 100.0),
            t.timings_s.total * 1e3,
            id = escape(&t.id),
        );
    }
    page.push_str("</table>");
    for t in &report.targets {
        target_section(&mut page, report, t, chain.as_ref());
    }
    page.push_str("</body></html>\n");
    page
}

fn target_section(page: &mut String, report: &Report, t: &TargetReport, chain: Option<&Chain>) {
    let _ = write!(
        page,
        "<h2 id=\"{id}\">{id} {}</h2>",
        badge(t.outcome),
        id = escape(&t.id)
    );
    if let Some(reason) = &t.reason {
        let _ = write!(page, "<p>{}</p>", escape(reason));
    }
    let c = &t.thresholds;
    if let Some(v) = &t.verification {
        page.push_str("<table><tr><th>measured at the achieved state</th><th>value</th><th>bound</th><th>margin</th><th></th></tr>");
        let rows = [
            (
                "axis error e_axis",
                v.axis_error_rad.to_degrees(),
                format!("≤ {:.2}°", c.axis_max_rad.to_degrees()),
                (c.axis_max_rad - v.axis_error_rad) / c.axis_max_rad,
                "°",
            ),
            (
                "lateral error e_lat",
                v.lateral_error_m * 1e3,
                format!("≤ {:.1} mm", c.lateral_max_m * 1e3),
                (c.lateral_max_m - v.lateral_error_m) / c.lateral_max_m,
                " mm",
            ),
            (
                "axial distance d_axial",
                v.axial_distance_m * 1e3,
                format!(
                    "{:.0}–{:.0} mm",
                    c.standoff_min_m * 1e3,
                    c.standoff_max_m * 1e3
                ),
                ((v.axial_distance_m - c.standoff_min_m)
                    .min(c.standoff_max_m - v.axial_distance_m))
                    / ((c.standoff_max_m - c.standoff_min_m) / 2.0),
                " mm",
            ),
            (
                "bottom visible V",
                v.visibility * 100.0,
                format!("≥ {:.0} %", c.visibility_min * 100.0),
                (v.visibility - c.visibility_min) / (1.0 - c.visibility_min).max(1e-9),
                " %",
            ),
        ];
        for (name, value, bound, margin, unit) in rows {
            let width = (margin.clamp(-1.0, 1.0).abs() * 80.0).max(2.0);
            let class = if margin < 0.0 { "bar bad" } else { "bar" };
            let _ = write!(
                page,
                "<tr><td>{name}</td><td>{value:.2}{unit}</td><td>{bound}</td><td>{:.0} %</td><td style=\"text-align:left\"><span class=\"{class}\" style=\"width:{width:.0}px\"></span></td></tr>",
                margin * 100.0
            );
        }
        let _ = write!(
            page,
            "</table><p class=muted>V closed form {:.1} %, inside the image {:.1} % · gaze error {:.2}° · against the nominal view: position {:.1} mm, rotation {:.1}° (roll is free, so these are diagnostics)</p>",
            v.visibility_closed_form * 100.0,
            v.visibility_in_image * 100.0,
            v.gaze_error_rad.to_degrees(),
            v.position_error_m * 1e3,
            v.angular_error_rad.to_degrees()
        );
    }
    let target = Target {
        opening: Vector3::from(t.target_base.opening_m),
        axis: nalgebra::Unit::new_normalize(Vector3::from(t.target_base.axis)),
        length: t.cavity.length_m,
        inner_radius: t.cavity.inner_radius_m,
        outer_radius: t.cavity.outer_radius_m,
    };
    let state = t
        .executed
        .as_ref()
        .map(|e| e.achieved_joints_rad.clone())
        .filter(|q| !q.is_empty())
        .or_else(|| t.candidates.first().map(|c| c.candidate.joints_rad.clone()))
        .or_else(|| t.best_infeasible.as_ref().map(|b| b.joints_rad.clone()));
    if let (Some(chain), Some(q)) = (chain, state) {
        let tip_from_camera = report.robot.tip_from_camera.to_iso();
        let camera = camera_fk(chain, &q, &tip_from_camera);
        let caption = if t.executed.is_some() {
            "achieved state"
        } else {
            "best candidate (not executed)"
        };
        let scene = SceneState {
            chain,
            q: &q,
            camera: &camera,
            target: &target,
            target_id: &t.id,
        };
        let _ = write!(
            page,
            "<div class=views><figure>{}<figcaption>top view (base x right, y up), {caption}</figcaption></figure>\
             <figure>{}<figcaption>side view (base x right, z up)</figcaption></figure>\
             <figure>{}<figcaption>eye-in-hand view: bottom samples visible through the aperture (green) or hidden (red)</figcaption></figure></div>",
            scene_view(report, &scene, Projection::Top),
            scene_view(report, &scene, Projection::Side),
            camera_view(
                &report.robot.camera,
                &camera,
                &target,
                t.thresholds.clearance_m,
                t.thresholds.visibility_samples
            ),
        );
    }
    super::photos::photos(page, report, t, chain);
    if !t.candidates.is_empty() {
        page.push_str("<table><tr><th>rank</th><th>J_hard</th><th>J_quality</th><th>refined from</th><th>min slack</th><th>planning</th></tr>");
        for c in &t.candidates {
            let before = c
                .candidate
                .refinement
                .as_ref()
                .map_or("–".to_owned(), |r| format!("{:.4}", r.before.quality));
            let planning = match &c.planning.reason {
                Some(reason) => format!("{}: {}", c.planning.status, escape(reason)),
                None => c.planning.status.to_string(),
            };
            let _ = write!(
                page,
                "<tr><td>{}</td><td>{:.2e}</td><td>{:.4}</td><td>{before}</td><td>{:.3}</td><td style=\"text-align:left\">{planning}</td></tr>",
                c.candidate.rank,
                c.candidate.hard_cost,
                c.candidate.quality_cost,
                c.candidate.min_slack
            );
        }
        page.push_str("</table>");
    }
    let s = &t.timings_s;
    let _ = write!(
        page,
        "<p class=muted>time: source {:.2} ms · search {:.2} ms · refine {:.2} ms · plan {:.2} ms · execute {:.2} ms · verify {:.2} ms · total {:.2} ms</p>",
        s.source * 1e3,
        s.search * 1e3,
        s.refine * 1e3,
        s.plan * 1e3,
        s.execute * 1e3,
        s.verify * 1e3,
        s.total * 1e3
    );
}

/// The scene at state `q`: obstacles grey, robot blue, the target's axis, the camera frustum.
struct SceneState<'a> {
    chain: &'a Chain,
    q: &'a [f64],
    camera: &'a Iso,
    target: &'a Target,
    target_id: &'a str,
}

fn scene_view(report: &Report, s: &SceneState<'_>, view: Projection) -> String {
    let (chain, q, camera, target) = (s.chain, s.q, s.camera, s.target);
    let mut svg = Svg::new(view);
    for o in &report.scene {
        let class = if o.name == s.target_id {
            "target"
        } else {
            "obstacle"
        };
        svg.segments(
            &wireframe::geometry(&o.geometry, &o.base_from_shape.to_iso()),
            class,
        );
    }
    let mut frames = vec![Iso::identity(); chain.dof() + 1];
    crate::robot::fk_frames(chain, q, &mut frames);
    for body in &chain.bodies {
        for (pose, shape) in &body.shapes {
            svg.segments(
                &wireframe::shape(shape, &(frames[body.frame] * pose)),
                "robot",
            );
        }
    }
    let bottom = target.bottom();
    svg.segments(
        &[(target.opening - target.axis.into_inner() * 0.1, bottom)],
        "axis",
    );
    svg.segments(
        &wireframe::frustum(
            camera,
            &report.robot.camera,
            (bottom - camera.translation.vector).norm(),
        ),
        "frustum",
    );
    svg.render(340.0, 260.0)
}

/// What the camera sees of the bottom: the projected rim and each bottom sample.
fn camera_view(
    intrinsics: &Intrinsics,
    camera: &Iso,
    target: &Target,
    clearance: f64,
    samples: u32,
) -> String {
    let scale = 0.5;
    let (w, h) = (
        f64::from(intrinsics.width) * scale,
        f64::from(intrinsics.height) * scale,
    );
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\"><rect width=\"{w:.0}\" height=\"{h:.0}\" fill=\"#1b1b1b\"/>"
    );
    let camera_from_base = camera.inverse();
    let project = |p: &Vector3<f64>| {
        intrinsics
            .project(&camera_from_base.transform_point(&Point3::from(*p)).coords)
            .map(|(u, v)| (u * scale, v * scale))
    };
    let (x, y) = crate::observe::orthonormal_pair(&target.axis);
    for (radius, depth, colour) in [
        (target.outer_radius, 0.0, "#bbb"),
        (target.inner_radius, 0.0, "#eee"),
        (target.inner_radius, target.length, "#666"),
    ] {
        let points: Vec<String> = (0..=48)
            .filter_map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 48.0;
                let p = target.opening
                    + target.axis.into_inner() * depth
                    + (x * a.cos() + y * a.sin()) * radius;
                project(&p).map(|(u, v)| format!("{u:.1},{v:.1}"))
            })
            .collect();
        let _ = write!(
            out,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.2\"/>",
            points.join(" ")
        );
    }
    for (pixel, visible) in bottom_samples(camera, target, clearance, intrinsics, samples) {
        if let Some((u, v)) = pixel {
            let colour = if visible { "#3ecf5a" } else { "#e0443a" };
            let _ = write!(
                out,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"1.3\" fill=\"{colour}\"/>",
                u * scale,
                v * scale
            );
        }
    }
    out.push_str("</svg>");
    out
}

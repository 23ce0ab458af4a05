//! The reading benchmark's tables (per gap size, per pixels across the gap, the acuity model
//! against the outcome) and its plot.

use std::fmt::Write;

use serde::Serialize;

use super::run::{READABLE_PX, ReadingRecord};
use crate::read::ReadStatus;

/// One row: a bin of records and what became of them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReadingRow {
    /// The bin, as printed.
    pub bin: String,
    /// Optotypes in it.
    pub n: usize,
    /// Read correctly, %.
    pub correct_pct: f64,
    /// Read confidently in another direction.
    pub wrong: usize,
    /// Found but unreadable, %.
    pub unreadable_pct: f64,
    /// Not found, %.
    pub not_found_pct: f64,
}

fn row(bin: String, records: &[&ReadingRecord]) -> ReadingRow {
    let n = records.len();
    let pct = |s: ReadStatus| {
        let k = records.iter().filter(|r| r.status == s).count();
        if n == 0 {
            0.0
        } else {
            100.0 * k as f64 / n as f64
        }
    };
    ReadingRow {
        bin,
        n,
        correct_pct: pct(ReadStatus::Correct),
        wrong: records
            .iter()
            .filter(|r| r.status == ReadStatus::Wrong)
            .count(),
        unreadable_pct: pct(ReadStatus::Unreadable),
        not_found_pct: pct(ReadStatus::NotFound),
    }
}

/// Rows by gap size (mm bins).
pub fn by_gap(records: &[ReadingRecord]) -> Vec<ReadingRow> {
    let edges = [0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0];
    edges
        .windows(2)
        .map(|w| {
            let inside: Vec<&ReadingRecord> = records
                .iter()
                .filter(|r| (w[0]..w[1]).contains(&(r.gap_m * 1e3)))
                .collect();
            row(format!("{}–{} mm", w[0], w[1]), &inside)
        })
        .collect()
}

/// Rows by camera pixels across the gap (the acuity model's quantity), wholly visible rings.
pub fn by_pixels(records: &[ReadingRecord]) -> Vec<ReadingRow> {
    let edges = [0.0, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0, f64::INFINITY];
    edges
        .windows(2)
        .map(|w| {
            let inside: Vec<&ReadingRecord> = records
                .iter()
                .filter(|r| r.visible && (w[0]..w[1]).contains(&r.pixels_per_gap))
                .collect();
            let bin = if w[1].is_finite() {
                format!("{}–{} px", w[0], w[1])
            } else {
                format!("≥ {} px", w[0])
            };
            row(bin, &inside)
        })
        .collect()
}

/// The acuity model's prediction (readable: the whole ring visible and at least
/// [`READABLE_PX`] pixels across the gap) against what was read.
pub fn by_prediction(records: &[ReadingRecord]) -> Vec<ReadingRow> {
    [true, false]
        .iter()
        .map(|&p| {
            let inside: Vec<&ReadingRecord> =
                records.iter().filter(|r| r.predicted() == p).collect();
            let bin = if p {
                "predicted readable"
            } else {
                "predicted not readable"
            };
            row(bin.to_owned(), &inside)
        })
        .collect()
}

fn table(out: &mut String, first: &str, rows: &[ReadingRow]) {
    let _ = writeln!(
        out,
        "| {first} | optotypes | correct (%) | confidently wrong | unreadable (%) | not found (%) |"
    );
    out.push_str("|---|---:|---:|---:|---:|---:|\n");
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} | {} | {:.1} | {:.1} |",
            r.bin, r.n, r.correct_pct, r.wrong, r.unreadable_pct, r.not_found_pct
        );
    }
}

/// The markdown the command prints and writes.
pub fn reading_markdown(records: &[ReadingRecord], views: usize, seed: u64) -> String {
    let mut out = String::new();
    let wrong = records
        .iter()
        .filter(|r| r.status == ReadStatus::Wrong)
        .count();
    let confident = records
        .iter()
        .filter(|r| matches!(r.status, ReadStatus::Correct | ReadStatus::Wrong))
        .count();
    let _ = writeln!(
        out,
        "Reading on {views} rendered views (seed {seed}): standoff 0.08–0.38 m, axis error 0–25°, lateral offset 0–8 mm, any roll; three Landolt C's per chart, gaps 0.3–4 mm.\n"
    );
    let _ = writeln!(
        out,
        "Confidently wrong: {wrong} of {} optotypes ({:.2} %), {wrong} of {confident} confident readings.\n",
        records.len(),
        100.0 * wrong as f64 / records.len().max(1) as f64
    );
    out.push_str("By gap size:\n\n");
    table(&mut out, "gap", &by_gap(records));
    out.push_str("\nBy camera pixels across the gap (rings wholly visible):\n\n");
    table(&mut out, "pixels per gap", &by_pixels(records));
    let _ = writeln!(
        out,
        "\nThe acuity model (readable: the whole ring visible through the aperture and in the image, ≥ {READABLE_PX} px across the gap):\n"
    );
    table(&mut out, "model", &by_prediction(records));
    out
}

/// A page with the read-correct rate against pixels per gap, one line per gap size.
pub fn reading_html(records: &[ReadingRecord], markdown: &str) -> String {
    let (w, h, pad) = (640.0, 360.0, 40.0);
    let edges = [
        0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0, 16.0,
    ];
    let x = |px: f64| pad + (px.min(16.0) / 16.0) * (w - 2.0 * pad);
    let y = |rate: f64| h - pad - rate * (h - 2.0 * pad);
    let groups = [
        ("gap < 1 mm", 0.0, 1e-3, "#d9534f"),
        ("1–2 mm", 1e-3, 2e-3, "#f0ad4e"),
        ("≥ 2 mm", 2e-3, 1.0, "#2fbf4a"),
    ];
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\
         <line x1=\"{pad}\" y1=\"{b}\" x2=\"{r}\" y2=\"{b}\" stroke=\"#333\"/><line x1=\"{pad}\" y1=\"{pad}\" x2=\"{pad}\" y2=\"{b}\" stroke=\"#333\"/>\
         <text x=\"{cx}\" y=\"{t}\" text-anchor=\"middle\">camera pixels across the gap</text>\
         <text x=\"12\" y=\"{pad}\">read correctly</text>",
        b = h - pad,
        r = w - pad,
        cx = w / 2.0,
        t = h - 8.0
    );
    for px in [0.0, 2.0, 4.0, 8.0, 12.0, 16.0] {
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{px}</text>",
            x(px),
            h - pad + 14.0
        );
    }
    for rate in [0.0, 0.5, 1.0] {
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{rate}</text>",
            pad - 4.0,
            y(rate) + 4.0
        );
    }
    for (i, (name, lo, hi, colour)) in groups.iter().enumerate() {
        let points: Vec<String> = edges
            .windows(2)
            .filter_map(|e| {
                let inside: Vec<&ReadingRecord> = records
                    .iter()
                    .filter(|r| {
                        r.visible
                            && (*lo..*hi).contains(&r.gap_m)
                            && (e[0]..e[1]).contains(&r.pixels_per_gap)
                    })
                    .collect();
                (inside.len() >= 3).then(|| {
                    let rate = inside
                        .iter()
                        .filter(|r| r.status == ReadStatus::Correct)
                        .count() as f64
                        / inside.len() as f64;
                    format!("{:.1},{:.1}", x((e[0] + e[1]) / 2.0), y(rate))
                })
            })
            .collect();
        let _ = write!(
            svg,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" fill=\"{colour}\">{name}</text>",
            points.join(" "),
            w - pad - 90.0,
            pad + 16.0 * i as f64 + 10.0
        );
    }
    svg.push_str("</svg>");
    let escaped = markdown
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>cylrun bench-reading</title></head>\
         <body><h1>cylrun bench-reading</h1>{svg}<pre>{escaped}</pre></body></html>\n"
    )
}

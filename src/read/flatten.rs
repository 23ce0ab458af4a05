//! Flat-fielding the rectified bottom: each visible pixel over the paper's level around it,
//! so a C is as dark against its paper in the rim's shadow, under vignetting or a weak light
//! as in full light (issue #38: reading where a person would read).
//!
//! The paper's level is a grey-scale closing of the bottom (a max filter, then a min filter,
//! over a square window wider than any stroke): it removes the dark strokes and keeps a step
//! in the light, such as the rim's shadow's edge, where it is. Each filter is separable and
//! runs in constant time per pixel (van Herk 1992; Gil & Werman 1993).

use super::rectify::Rectified;

/// The widest C's stroke the window removes, m: a C whose outer diameter (five gaps) is the
/// ASTM pipe's 50 mm bore has a 10 mm gap and stroke. A narrower window (6 mm) read 1 % more
/// of the `tune` split's `--hard` views but read one confidently wrong: a thin crescent of
/// shadow narrower than the window is taken for ink either way.
const STROKE_MAX_M: f64 = 10e-3;

/// `bottom` with each visible pixel divided by the paper's level around it (hidden pixels
/// stay hidden); 1 is paper, the ink its share of the paper's light.
pub fn flatten(bottom: &Rectified) -> Rectified {
    let n = bottom.size;
    // Half a window: a stroke's centre is within half a stroke of paper on either side.
    let radius = (0.6 * STROKE_MAX_M / bottom.metres_per_px).ceil() as usize;
    let hidden_low = |v: &Option<f32>| v.unwrap_or(f32::NEG_INFINITY);
    let mut paper: Vec<f32> = bottom.intensity.iter().map(hidden_low).collect();
    filter_rows(&mut paper, n, radius, f32::max, f32::NEG_INFINITY);
    filter_cols(&mut paper, n, radius, f32::max, f32::NEG_INFINITY);
    // The min filter looks at visible pixels only.
    for (p, v) in paper.iter_mut().zip(&bottom.intensity) {
        if v.is_none() {
            *p = f32::INFINITY;
        }
    }
    filter_rows(&mut paper, n, radius, f32::min, f32::INFINITY);
    filter_cols(&mut paper, n, radius, f32::min, f32::INFINITY);
    let intensity = (bottom.intensity.iter().zip(&paper))
        .map(|(v, p)| v.map(|v| if *p > 1e-6 { v / p } else { 1.0 }))
        .collect();
    Rectified {
        size: n,
        metres_per_px: bottom.metres_per_px,
        intensity,
    }
}

/// Each row of the `n` × `n` image `values` replaced by its running `op` (max or min) over
/// `radius` on either side; `identity` is `op`'s identity (beyond the image).
fn filter_rows(
    values: &mut [f32],
    n: usize,
    radius: usize,
    op: fn(f32, f32) -> f32,
    identity: f32,
) {
    let mut line = vec![0.0; n];
    for r in 0..n {
        line.copy_from_slice(&values[r * n..(r + 1) * n]);
        running(&line, &mut values[r * n..(r + 1) * n], radius, op, identity);
    }
}

/// As [`filter_rows`], down the columns.
fn filter_cols(
    values: &mut [f32],
    n: usize,
    radius: usize,
    op: fn(f32, f32) -> f32,
    identity: f32,
) {
    let (mut line, mut out) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..n {
        for r in 0..n {
            line[r] = values[r * n + c];
        }
        running(&line, &mut out, radius, op, identity);
        for r in 0..n {
            values[r * n + c] = out[r];
        }
    }
}

/// `out[i] = op` over `line[i − radius ..= i + radius]`: van Herk–Gil–Werman, with blocks of
/// the window's width, a prefix and a suffix `op` in each.
fn running(line: &[f32], out: &mut [f32], radius: usize, op: fn(f32, f32) -> f32, identity: f32) {
    let n = line.len();
    let w = 2 * radius + 1;
    // The line padded by `radius` on both sides, to a whole number of blocks.
    let len = (n + 2 * radius).div_ceil(w) * w;
    let at = |i: usize| {
        i.checked_sub(radius)
            .and_then(|j| line.get(j))
            .copied()
            .unwrap_or(identity)
    };
    let (mut prefix, mut suffix) = (vec![identity; len], vec![identity; len]);
    for i in 0..len {
        prefix[i] = if i % w == 0 {
            at(i)
        } else {
            op(prefix[i - 1], at(i))
        };
    }
    for i in (0..len).rev() {
        suffix[i] = if i % w == w - 1 {
            at(i)
        } else {
            op(suffix[i + 1], at(i))
        };
    }
    // The window of out[i] is padded [i, i + w − 1]: a suffix of one block, a prefix of the next.
    for (i, o) in out.iter_mut().enumerate() {
        *o = op(suffix[i], prefix[i + w - 1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(line: &[f32], radius: usize, op: fn(f32, f32) -> f32, identity: f32) -> Vec<f32> {
        (0..line.len())
            .map(|i| {
                let lo = i.saturating_sub(radius);
                let hi = (i + radius).min(line.len() - 1);
                line[lo..=hi].iter().copied().fold(identity, op)
            })
            .collect()
    }

    #[test]
    fn the_running_filter_equals_the_brute_force_one() {
        let line: Vec<f32> = (0..37).map(|i| ((i * 7919) % 23) as f32).collect();
        for radius in [0, 1, 2, 5, 17, 40] {
            let mut out = vec![0.0; line.len()];
            running(&line, &mut out, radius, f32::max, f32::NEG_INFINITY);
            assert_eq!(
                out,
                brute(&line, radius, f32::max, f32::NEG_INFINITY),
                "{radius}"
            );
            running(&line, &mut out, radius, f32::min, f32::INFINITY);
            assert_eq!(
                out,
                brute(&line, radius, f32::min, f32::INFINITY),
                "{radius}"
            );
        }
    }

    #[test]
    fn a_stroke_in_a_shadow_is_as_dark_as_one_in_the_light_and_the_edge_stays() {
        // Left half lit (paper 0.9), right half in shadow (paper 0.3); a 10 px dark stroke at
        // the paper's tenth in each, and a hidden border.
        let n = 200;
        let metres_per_px = 1e-4;
        let intensity = (0..n * n)
            .map(|i| {
                let (r, c) = (i / n, i % n);
                if r < 5 || c < 5 {
                    return None;
                }
                let paper = if c < 100 { 0.9 } else { 0.3 };
                let stroke = (40..50).contains(&c) || (150..160).contains(&c);
                Some(if stroke { paper * 0.1 } else { paper })
            })
            .collect();
        let flat = flatten(&Rectified {
            size: n,
            metres_per_px,
            intensity,
        });
        let at = |r: usize, c: usize| flat.intensity[r * n + c];
        assert_eq!(at(2, 50), None, "hidden stays hidden");
        for c in [20, 99, 100, 101, 120, 190] {
            let v = at(100, c).expect("visible");
            assert!((v - 1.0).abs() < 1e-5, "paper at {c}: {v}");
        }
        for c in [45, 155] {
            let v = at(100, c).expect("visible");
            assert!((v - 0.1).abs() < 1e-5, "ink at {c}: {v}");
        }
    }
}

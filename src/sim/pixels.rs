//! How the renderer integrates pixels. Flat surfaces (the background, a box's face) are shaded
//! so smoothly that a ray every other pixel, interpolated, gives what a ray per pixel would
//! (within a hundredth of a grey level); a tube gets a ray through every pixel centre; a pixel
//! at an edge — its centre or a neighbour's sees another surface — integrates all its
//! `n × n` rays, so edges are anti-aliased as a real sensor's are.

use image::GrayImage;
use rayon::prelude::*;

use super::exposure::{Radiance, subsamples};
use super::raycast::Part;
use super::render::{Prepared, RenderScene, Sample};
use crate::robot::{Intrinsics, Iso};

/// The coarse grid's spacing, px.
const STEP: usize = 3;

/// The coarse grid: every `STEP`th column and row, and the last.
struct Grid {
    xs: Vec<usize>,
    ys: Vec<usize>,
}

impl Grid {
    fn new(w: usize, h: usize) -> Self {
        let every_other = |n: usize| {
            let mut at: Vec<usize> = (0..n).step_by(STEP).collect();
            if at.last() != Some(&(n - 1)) {
                at.push(n - 1);
            }
            at
        };
        Self {
            xs: every_other(w),
            ys: every_other(h),
        }
    }

    /// The coarse cell `(gx, gy)` whose corners bracket pixel `(x, y)`.
    fn cell(&self, x: usize, y: usize) -> (usize, usize) {
        let last = |n: usize| n.saturating_sub(2);
        (
            (x / STEP).min(last(self.xs.len())),
            (y / STEP).min(last(self.ys.len())),
        )
    }
}

/// Whether a surface key is flat: the background or a box's face.
fn flat(key: u64) -> bool {
    key >> 62 < 2
}

/// Whether a surface key is a tube's bottom: its chart's strokes may be thinner than a pixel,
/// and fall between the centre rays.
fn charted(key: u64) -> bool {
    key >> 62 == 2 && (key >> 2) & 0b111 == Part::Bottom as u64
}

/// The pixels (row-major indices) whose centre ray or a neighbour's sees another surface or a
/// chart, and those on the border (what lies just outside the image is not known).
fn edge_pixels(keys: &[u64], w: usize, h: usize) -> Vec<usize> {
    (0..h)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..w)
                .filter(move |&x| {
                    if y == 0 || y + 1 == h || x == 0 || x + 1 == w {
                        return true;
                    }
                    let i = y * w + x;
                    let here = keys[i];
                    charted(here)
                        || [
                            i - w - 1,
                            i - w,
                            i - w + 1,
                            i - 1,
                            i + 1,
                            i + w - 1,
                            i + w,
                            i + w + 1,
                        ]
                        .iter()
                        .any(|&n| keys[n] != here)
                })
                .map(move |x| y * w + x)
        })
        .collect()
}

impl RenderScene {
    /// One pixel at an edge: the mean colour of its rays at `offsets` (the ray through its
    /// centre is `centre`), and the tube a mask gives it when at least half its rays agree.
    fn pixel(
        &self,
        prep: &Prepared,
        base_from_camera: &Iso,
        k: &Intrinsics,
        (u, v): (f64, f64),
        offsets: &[(f64, f64)],
        centre: &Sample,
    ) -> Sample {
        let samples: Vec<Sample> = offsets
            .iter()
            .map(|&(du, dv)| match (du, dv) {
                (0.0, 0.0) => *centre,
                _ => self.sample(prep, base_from_camera, k, u + du, v + dv),
            })
            .collect();
        let colour = [0, 1, 2]
            .map(|c| samples.iter().map(|s| s.colour[c]).sum::<f64>() / samples.len() as f64);
        let vote = |pick: fn(&Sample) -> Option<u32>| {
            samples.iter().filter_map(pick).find(|&t| {
                2 * samples.iter().filter(|s| pick(s) == Some(t)).count() >= samples.len()
            })
        };
        Sample {
            colour,
            body: vote(|s| s.body),
            opening: vote(|s| s.opening),
            surface: samples[0].surface,
        }
    }

    /// Linear intensity and each tube's body and opening masks (see the module's comment).
    pub(super) fn cast(
        &self,
        prep: &Prepared,
        base_from_camera: &Iso,
        k: &Intrinsics,
    ) -> (Radiance, Vec<GrayImage>, Vec<GrayImage>) {
        let (w, h) = (k.width as usize, k.height as usize);
        let offsets = subsamples(k.sensor.supersampling);
        let ray = |x: usize, y: usize| self.sample(prep, base_from_camera, k, x as f64, y as f64);
        let grid = Grid::new(w, h);
        let (nx, ny) = (grid.xs.len(), grid.ys.len());
        let mut coarse = vec![Sample::default(); nx * ny];
        coarse
            .par_chunks_mut(nx)
            .zip(&grid.ys)
            .for_each(|(row, &y)| {
                for (sample, &x) in row.iter_mut().zip(&grid.xs) {
                    *sample = ray(x, y);
                }
            });
        let at = |gx: usize, gy: usize| &coarse[gy * nx + gx];
        // A cell is smooth when its four corners see one flat surface.
        let smooth: Vec<bool> = (0..ny.saturating_sub(1) * nx.saturating_sub(1))
            .into_par_iter()
            .map(|c| {
                let (gx, gy) = (c % (nx - 1), c / (nx - 1));
                let key = at(gx, gy).surface;
                let (i0, i1) = (gx, gx + 1);
                let (j0, j1) = (gy, gy + 1);
                flat(key)
                    && (j0..=j1).all(|j| {
                        coarse[j * nx + i0..=j * nx + i1]
                            .iter()
                            .all(|s| s.surface == key)
                    })
            })
            .collect();
        // Whether a ray goes through pixel (x, y)'s centre: on the grid, or in a cell that is
        // not smooth.
        let traced = |x: usize, y: usize| {
            let (gx, gy) = grid.cell(x, y);
            let on = |g: &[usize], i: usize, v: usize| g[i] == v || g[i + 1] == v;
            (on(&grid.xs, gx, x) && on(&grid.ys, gy, y)) || !smooth[gy * (nx - 1) + gx]
        };
        let one = |x: usize, y: usize| -> Sample {
            let (gx, gy) = grid.cell(x, y);
            let (x0, x1, y0, y1) = (grid.xs[gx], grid.xs[gx + 1], grid.ys[gy], grid.ys[gy + 1]);
            if (x == x0 || x == x1) && (y == y0 || y == y1) {
                return *at(
                    gx + usize::from(x == x1 && x != x0),
                    gy + usize::from(y == y1 && y != y0),
                );
            }
            if !smooth[gy * (nx - 1) + gx] {
                return ray(x, y);
            }
            let tx = (x - x0) as f64 / (x1 - x0) as f64;
            let ty = (y - y0) as f64 / (y1 - y0) as f64;
            let mix = |a: f64, b: f64, t: f64| a + (b - a) * t;
            let colour = std::array::from_fn(|c| {
                let top = mix(at(gx, gy).colour[c], at(gx + 1, gy).colour[c], tx);
                let bottom = mix(at(gx, gy + 1).colour[c], at(gx + 1, gy + 1).colour[c], tx);
                mix(top, bottom, ty)
            });
            Sample {
                colour,
                body: None,
                opening: None,
                surface: at(gx, gy).surface,
            }
        };
        let mut pixels = vec![Sample::default(); w * h];
        pixels.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, sample) in row.iter_mut().enumerate() {
                *sample = one(x, y);
            }
        });
        let keys: Vec<u64> = pixels.par_iter().map(|p| p.surface).collect();
        let edges = if self.every_ray {
            (0..w * h).collect()
        } else {
            edge_pixels(&keys, w, h)
        };
        let mut refined = vec![Sample::default(); edges.len()];
        refined.par_iter_mut().zip(&edges).for_each(|(out, &i)| {
            let (x, y) = (i % w, i / w);
            let centre = if traced(x, y) { pixels[i] } else { ray(x, y) };
            let at = (x as f64, y as f64);
            *out = self.pixel(prep, base_from_camera, k, at, &offsets, &centre);
        });
        for (&i, sample) in edges.iter().zip(refined) {
            pixels[i] = sample;
        }
        let (w, h) = (k.width, k.height);
        let mut linear = vec![0f32; 3 * pixels.len()];
        linear
            .par_chunks_mut(3)
            .zip(&pixels)
            .for_each(|(out, p)| out.copy_from_slice(&p.colour.map(|c| c as f32)));
        let radiance = Radiance::from_raw(w, h, linear).expect("three channels per pixel");
        // A tube's masks are empty outside the image rectangle its bounding sphere projects to.
        let mask = |tube: usize, pick: fn(&Sample) -> Option<u32>| {
            let [u0, v0, u1, v1] = prep.rects[tube];
            let span = |lo: f64, hi: f64, n: u32| {
                let n = f64::from(n);
                (lo.clamp(0.0, n).floor() as usize)..((hi + 1.0).clamp(0.0, n).ceil() as usize)
            };
            let mut raw = vec![0u8; pixels.len()];
            for y in span(v0, v1, h) {
                for x in span(u0, u1, w) {
                    let i = y * w as usize + x;
                    if pick(&pixels[i]) == Some(tube as u32) {
                        raw[i] = 255;
                    }
                }
            }
            GrayImage::from_raw(w, h, raw).expect("one channel per pixel")
        };
        let (body, opening) = rayon::join(
            || {
                (0..self.tubes.len())
                    .into_par_iter()
                    .map(|t| mask(t, |p| p.body))
                    .collect()
            },
            || {
                (0..self.tubes.len())
                    .into_par_iter()
                    .map(|t| mask(t, |p| p.opening))
                    .collect()
            },
        );
        (radiance, body, opening)
    }
}

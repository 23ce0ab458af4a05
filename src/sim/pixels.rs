//! How the renderer integrates pixels. Flat surfaces (the background, a box's face) are shaded
//! so smoothly that a ray every other pixel, interpolated, gives what a ray per pixel would
//! (within a hundredth of a grey level); a tube gets a ray through every pixel centre; a pixel
//! at an edge — its centre or a neighbour's sees another surface, or its centre is within a
//! pixel of a chart's stroke — integrates its `n × n` rays, so edges are anti-aliased as a
//! real sensor's are (when its four corner rays see its centre's surface, the edge passes
//! beside it and they stand for the grid).

use image::GrayImage;
use rayon::prelude::*;

use super::exposure::{Radiance, subsamples};
use super::render::{Prepared, RenderScene, Sample};
use crate::robot::{Intrinsics, Iso, MAX_SUPERSAMPLING};

/// What the rays give a view: its linear intensity and, per tube, its body and opening masks
/// and the number of pixels in the opening's.
pub(super) struct Cast {
    pub(super) radiance: Radiance,
    pub(super) body: Vec<GrayImage>,
    pub(super) opening: Vec<GrayImage>,
    pub(super) opening_pixels: Vec<usize>,
}

/// The most rays a pixel integrates.
const MAX_RAYS: usize = (MAX_SUPERSAMPLING * MAX_SUPERSAMPLING) as usize;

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

/// The bit of a pixel's key that says its centre ray sees detail finer than a pixel
/// ([`Sample::fine`]); no surface key uses it.
const FINE: u64 = 1 << 61;

/// A centre ray's key: its surface, and whether finer detail is near.
fn key(s: &Sample) -> u64 {
    s.surface | if s.fine { FINE } else { 0 }
}

/// Per row, the pixels (columns) whose centre ray or a neighbour's sees another surface, or
/// whose centre ray sees detail finer than a pixel. `keys` are the centre rays' [`key`]s of
/// the image framed by one pixel on every side.
fn edge_pixels(keys: &[u64], w: usize, h: usize) -> Vec<Vec<usize>> {
    let stride = w + 2;
    (0..h)
        .into_par_iter()
        .map(|y| {
            let [up, here, down] = [y, y + 1, y + 2].map(|j| &keys[j * stride..][..stride]);
            (0..w)
                .filter(|&x| {
                    let centre = here[x + 1];
                    let other = |n: u64| (n ^ centre) & !FINE;
                    // Every neighbour at once, without a branch per neighbour.
                    let around = other(up[x]) | other(up[x + 1]) | other(up[x + 2]);
                    let beside = other(here[x]) | other(here[x + 2]);
                    let below = other(down[x]) | other(down[x + 1]) | other(down[x + 2]);
                    centre & FINE != 0 || (around | beside | below) != 0
                })
                .collect()
        })
        .collect()
}

impl RenderScene {
    /// One pixel at an edge: the mean colour of its rays at `offsets` (an `n × n` grid; the ray
    /// through its centre is `centre`), and the tube a mask gives it when at least half its
    /// rays agree. The grid's four corners go first: when they see the centre's surface and
    /// no finer detail is near, the pixel lies on one side of the edge and they stand for
    /// the rest of the grid (not in the reference mode, [`RenderScene::every_ray`]).
    fn pixel(
        &self,
        prep: &Prepared,
        base_from_camera: &Iso,
        k: &Intrinsics,
        (u, v): (f64, f64),
        offsets: &[(f64, f64)],
        centre: &Sample,
    ) -> Sample {
        let n = offsets.len();
        let side = k.sensor.supersampling.max(1) as usize;
        let mut rays: [Option<Sample>; MAX_RAYS] = [None; MAX_RAYS];
        let cast = |rays: &mut [Option<Sample>], i: usize| {
            rays[i].get_or_insert_with(|| match offsets[i] {
                (0.0, 0.0) => *centre,
                (du, dv) => self.sample(prep, base_from_camera, k, u + du, v + dv),
            });
        };
        let corners = [0, side - 1, n - side, n - 1];
        for i in corners {
            cast(&mut rays, i);
        }
        let one_side = !self.every_ray
            && !centre.fine
            && corners
                .iter()
                .all(|&i| rays[i].is_some_and(|s| s.surface == centre.surface));
        if one_side {
            if let Some(i) = offsets.iter().position(|&o| o == (0.0, 0.0)) {
                rays[i] = Some(*centre);
            }
        } else {
            for i in 0..n {
                cast(&mut rays, i);
            }
        }
        let traced = || rays[..n].iter().flatten();
        let m = traced().count();
        let mut colour = [0.0; 3];
        for s in traced() {
            for (sum, c) in colour.iter_mut().zip(s.colour) {
                *sum += c;
            }
        }
        let vote = |of: fn(&Sample) -> Option<u32>| {
            traced()
                .filter_map(of)
                .find(|&t| 2 * traced().filter(|s| of(s) == Some(t)).count() >= m)
        };
        Sample {
            colour: colour.map(|c| c / m as f64),
            body: vote(|s| s.body),
            opening: vote(|s| s.opening),
            surface: centre.surface,
            fine: centre.fine,
        }
    }

    /// What the rays give the view (see the module's comment).
    pub(super) fn cast(&self, prep: &Prepared, base_from_camera: &Iso, k: &Intrinsics) -> Cast {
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
        // Each row a cell at a time: a pixel on a corner is the coarse sample, one in a cell
        // that is not smooth casts its ray, the others interpolate their cell's corners. The
        // row's intensities and keys are written as it goes (the keys frame the image with
        // the rays one pixel outside it, which decide whether a border pixel is at an edge);
        // its pixels with a centre ray keep their samples, by column.
        let stride = w + 2;
        let outside = |x: f64, y: f64| key(&self.sample(prep, base_from_camera, k, x, y));
        let mut linear = vec![0f32; 3 * w * h];
        let mut keys = vec![0u64; stride * (h + 2)];
        let (top, rest) = keys.split_at_mut(stride);
        let (inner, bottom) = rest.split_at_mut(stride * h);
        let traced: Vec<Vec<(usize, Sample)>> = linear
            .par_chunks_mut(3 * w)
            .zip(inner.par_chunks_mut(stride))
            .enumerate()
            .map(|(y, (intensity, keys))| {
                let gy = grid.cell(0, y).1;
                let (y0, y1) = (grid.ys[gy], grid.ys[gy + 1]);
                let ty = (y - y0) as f64 / (y1 - y0) as f64;
                let on_row = y == y0 || y == y1;
                let cells = &smooth[gy * (nx - 1)..][..nx - 1];
                let rays = cells.iter().zip(grid.xs.windows(2));
                let rays: usize = rays.filter(|(s, _)| !**s).map(|(_, x)| x[1] - x[0]).sum();
                let mut traced = Vec::with_capacity(rays + 1 + if on_row { nx } else { 0 });
                let corner_row = gy + usize::from(y == y1 && y != y0);
                for gx in 0..nx - 1 {
                    let (x0, x1) = (grid.xs[gx], grid.xs[gx + 1]);
                    let end = if gx + 2 == nx { x1 + 1 } else { x1 };
                    let smooth_cell = smooth[gy * (nx - 1) + gx];
                    let (a, b) = (at(gx, gy), at(gx + 1, gy));
                    let (c, d) = (at(gx, gy + 1), at(gx + 1, gy + 1));
                    for x in x0..end {
                        let corner = on_row && (x == x0 || x == x1);
                        let (colour, surface) = if corner || !smooth_cell {
                            let s = if corner {
                                *at(gx + usize::from(x == x1 && x != x0), corner_row)
                            } else {
                                ray(x, y)
                            };
                            traced.push((x, s));
                            (s.colour, key(&s))
                        } else {
                            let tx = (x - x0) as f64 / (x1 - x0) as f64;
                            let mix = |p: f64, q: f64, t: f64| p + (q - p) * t;
                            let colour = std::array::from_fn(|ch| {
                                let top = mix(a.colour[ch], b.colour[ch], tx);
                                let bottom = mix(c.colour[ch], d.colour[ch], tx);
                                mix(top, bottom, ty)
                            });
                            (colour, a.surface)
                        };
                        intensity[3 * x..3 * x + 3].copy_from_slice(&colour.map(|c| c as f32));
                        keys[x + 1] = surface;
                    }
                }
                if !self.every_ray {
                    keys[0] = outside(-1.0, y as f64);
                    keys[w + 1] = outside(w as f64, y as f64);
                }
                traced
            })
            .collect();
        let edges = if self.every_ray {
            vec![(0..w).collect(); h]
        } else {
            for (frame, y) in [(top, -1.0), (bottom, h as f64)] {
                frame
                    .par_iter_mut()
                    .enumerate()
                    .for_each(|(x, key)| *key = outside(x as f64 - 1.0, y));
            }
            edge_pixels(&keys, w, h)
        };
        // Each row's edge pixels, with the samples of the row's centre rays where they were cast
        // (both by column).
        let refined: Vec<Vec<Sample>> = edges
            .par_iter()
            .zip(&traced)
            .enumerate()
            .map(|(y, (xs, traced))| {
                let mut traced = traced.iter().peekable();
                let mut centre = |x: usize| {
                    while traced.next_if(|&&(at, _)| at < x).is_some() {}
                    match traced.peek() {
                        Some(&&(at, s)) if at == x => s,
                        _ => ray(x, y),
                    }
                };
                xs.iter()
                    .map(|&x| {
                        let centre = centre(x);
                        let at = (x as f64, y as f64);
                        self.pixel(prep, base_from_camera, k, at, &offsets, &centre)
                    })
                    .collect()
            })
            .collect();
        linear
            .par_chunks_mut(3 * w)
            .zip(edges.par_iter().zip(&refined))
            .for_each(|(row, (xs, refined))| {
                for (&x, sample) in xs.iter().zip(refined) {
                    row[3 * x..3 * x + 3].copy_from_slice(&sample.colour.map(|c| c as f32));
                }
            });
        // Only a ray that hits a tube gives a pixel to its masks: an edge pixel's is its rays'
        // vote, another's its centre ray's.
        let tubes = self.tubes.len();
        let masks = || -> Vec<Vec<u8>> { (0..tubes).map(|_| vec![0; w * h]).collect() };
        let (mut body, mut opening, mut opening_pixels) = (masks(), masks(), vec![0; tubes]);
        let mut paint = |i: usize, s: &Sample| {
            if let Some(t) = s.body {
                body[t as usize][i] = 255;
            }
            if let Some(t) = s.opening {
                opening[t as usize][i] = 255;
                opening_pixels[t as usize] += 1;
            }
        };
        for (y, ((traced, xs), refined)) in traced.iter().zip(&edges).zip(&refined).enumerate() {
            let mut edge = xs.iter().peekable();
            for (x, s) in traced {
                while edge.next_if(|&&e| e < *x).is_some() {}
                if edge.peek() != Some(&x) {
                    paint(y * w + x, s);
                }
            }
            for (&x, s) in xs.iter().zip(refined) {
                paint(y * w + x, s);
            }
        }
        let (w, h) = (k.width, k.height);
        let image = |raw: Vec<u8>| GrayImage::from_raw(w, h, raw).expect("one channel per pixel");
        Cast {
            radiance: Radiance::from_raw(w, h, linear).expect("three channels per pixel"),
            body: body.into_iter().map(image).collect(),
            opening: opening.into_iter().map(image).collect(),
            opening_pixels,
        }
    }
}

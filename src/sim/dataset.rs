//! A labelled training set for the segmenter (`cylrun render --dataset`): random fixtures —
//! 1–5 pipes of random size on a board, at random tilts — seen from random distances and
//! rolls under random light, with distractor boxes beside the pipes and occluders in front of
//! them. Each view's labels are the instance ids of every pipe's body and opening.

use image::{GrayImage, Luma};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use std::f64::consts::{PI, TAU};

use super::render::{RenderBox, RenderScene, RenderTube, Rendered};
use crate::observe::{Chart, orthonormal_pair};
use crate::robot::Iso;

/// One view of the set: what to render and from where.
pub struct DatasetView {
    /// The scene.
    pub scene: RenderScene,
    /// The camera in the scene's frame (optical axis +z, x right, y down).
    pub camera: Iso,
}

/// A random colour: greys, wood, paint.
fn colour(rng: &mut Xoshiro256PlusPlus) -> [f64; 3] {
    let grey: f64 = rng.random_range(0.15..=0.85);
    let tinted = rng.random_bool(0.5);
    [0; 3].map(|_| {
        let tint = if tinted {
            rng.random_range(-0.12..=0.12)
        } else {
            0.0
        };
        (grey + tint).clamp(0.05, 0.95)
    })
}

/// The rotation taking +z to `axis`.
fn towards(axis: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), PI))
}

/// The view of `index` in the set of `seed`. The board's front face is the
/// plane x = 0, facing −x; z is up.
pub fn dataset_view(seed: u64, index: u64) -> DatasetView {
    let mut rng =
        Xoshiro256PlusPlus::seed_from_u64(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let board = Vector3::new(
        0.04,
        rng.random_range(0.3..=0.9),
        rng.random_range(0.12..=0.4),
    );
    let mut boxes = vec![
        RenderBox {
            base_from_box: Iso::translation(board.x / 2.0, 0.0, 0.0),
            half: board / 2.0,
            colour: colour(&mut rng),
        },
        // The table under the board and a wall behind it.
        RenderBox {
            base_from_box: Iso::translation(
                0.0,
                0.0,
                -board.z / 2.0 - rng.random_range(0.0..=0.1) - 0.01,
            ),
            half: Vector3::new(1.5, 1.5, 0.01),
            colour: colour(&mut rng),
        },
        RenderBox {
            base_from_box: Iso::translation(rng.random_range(0.2..=1.0), 0.0, 0.0),
            half: Vector3::new(0.01, 2.0, 2.0),
            colour: colour(&mut rng),
        },
    ];
    let mut tubes: Vec<RenderTube> = Vec::new();
    let wanted = rng.random_range(1..=5);
    for attempt in 0..40 {
        if tubes.len() == wanted {
            break;
        }
        let inner = rng.random_range(0.015..=0.035);
        let outer = inner + rng.random_range(0.003..=0.008);
        let length = rng.random_range(0.035..=0.08);
        let tilt = rng.random_range(0.0..=55f64.to_radians());
        let spin = rng.random_range(0.0..TAU);
        let axis = Vector3::new(tilt.cos(), tilt.sin() * spin.cos(), tilt.sin() * spin.sin());
        let bottom = Vector3::new(
            0.0,
            rng.random_range(-0.5..=0.5) * (board.y - 2.0 * outer),
            rng.random_range(-0.5..=0.5) * (board.z - 2.0 * outer).max(0.0),
        );
        let opening = bottom - axis * length;
        let apart = |t: &RenderTube| {
            let other = t.base_from_tube.translation.vector;
            let gap = t.outer + outer + 0.01;
            (other - opening).norm() > gap + 0.02 && (other.yz() - bottom.yz()).norm() > gap
        };
        if attempt > 0 && !tubes.iter().all(apart) {
            continue;
        }
        let items: Vec<(f64, f64, Option<[f64; 2]>)> = (0..rng.random_range(1..=3))
            .map(|_| {
                (
                    rng.random_range(0.001..=0.008),
                    rng.random_range(0.0..TAU),
                    None,
                )
            })
            .collect();
        let rotation = towards(&axis) * Rotation3::from_axis_angle(&Vector3::z_axis(), spin);
        tubes.push(RenderTube {
            id: format!("pipe_{}", tubes.len() + 1),
            base_from_tube: Iso::from_parts(opening.into(), rotation),
            inner,
            outer,
            length,
            chart: Chart::placed(&items, false),
            chart_axes: [Vector3::x(), Vector3::y()],
        });
    }
    // Distractors on the board and occluders in front of a pipe.
    for _ in 0..rng.random_range(0..=3) {
        let half = Vector3::new(
            rng.random_range(0.01..=0.06),
            rng.random_range(0.01..=0.06),
            rng.random_range(0.01..=0.06),
        );
        let centre = if rng.random_bool(0.5) {
            let t = &tubes[rng.random_range(0..tubes.len())];
            let at = t.base_from_tube.translation.vector;
            at + Vector3::new(
                -rng.random_range(0.03..=0.15),
                rng.random_range(-1.0..=1.0) * (t.outer + half.y),
                rng.random_range(-1.0..=1.0) * (t.outer + half.z),
            )
        } else {
            Vector3::new(
                -half.x,
                rng.random_range(-0.5..=0.5) * board.y,
                rng.random_range(-0.5..=0.5) * board.z,
            )
        };
        let yaw = rng.random_range(0.0..TAU);
        boxes.push(RenderBox {
            base_from_box: Iso::from_parts(
                centre.into(),
                Rotation3::from_axis_angle(&Vector3::x_axis(), yaw),
            ),
            half,
            colour: colour(&mut rng),
        });
    }
    // The camera: close to one pipe or back from the board, looking at it from within 55° of
    // the board's normal, at any roll.
    let close = rng.random_bool(0.5);
    let look = if close || rng.random_bool(0.5) {
        tubes[rng.random_range(0..tubes.len())]
            .base_from_tube
            .translation
            .vector
    } else {
        Vector3::new(0.0, rng.random_range(-0.2..=0.2) * board.y, 0.0)
    };
    let distance = if close {
        rng.random_range(0.14..=0.35)
    } else {
        rng.random_range(0.35..=0.9)
    };
    let off = rng.random_range(0.0..=55f64.to_radians());
    let around = rng.random_range(0.0..TAU);
    let from = -Vector3::new(
        off.cos(),
        off.sin() * around.cos(),
        off.sin() * around.sin(),
    );
    let camera = aimed(&mut rng, look, from, distance);
    DatasetView {
        scene: lit(&mut rng, tubes, boxes),
        camera,
    }
}

/// A camera `distance` from `look` in the direction `from`, aimed within 15 % of the distance
/// of it (in y and z), at any roll.
fn aimed(
    rng: &mut Xoshiro256PlusPlus,
    look: Vector3<f64>,
    from: Vector3<f64>,
    distance: f64,
) -> Iso {
    let aim = look
        + Vector3::new(
            0.0,
            rng.random_range(-0.3..=0.3),
            rng.random_range(-0.3..=0.3),
        ) * distance
            * 0.5;
    let position = look + from * distance;
    let z = (aim - position).normalize();
    let (e1, e2) = orthonormal_pair(&z);
    let roll = rng.random_range(0.0..TAU);
    let x = e1 * roll.cos() + e2 * roll.sin();
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, z.cross(&x), z]));
    Iso::from_parts(position.into(), rotation)
}

/// The scene of `tubes` and `boxes` under random light: the room light's position, the
/// headlight's share, the noise seed.
fn lit(rng: &mut Xoshiro256PlusPlus, tubes: Vec<RenderTube>, boxes: Vec<RenderBox>) -> RenderScene {
    let light = Vector3::new(
        rng.random_range(-0.8..=-0.1),
        rng.random_range(-0.6..=0.6),
        rng.random_range(0.2..=1.2),
    );
    RenderScene {
        tubes,
        boxes,
        light,
        headlight: rng.random_range(0.0..=0.8),
        seed: rng.random(),
        every_ray: false,
        conditions: Default::default(),
    }
}

/// View `index` of the set of `seed` of a given fixture (a mission's scene: `cylrun render
/// --dataset N --fixture`), for training a segmenter on the fixture it will see: the camera
/// close to one opening (half the views, 0.14–0.35 m) or back from the fixture (0.35–0.9 m),
/// within 55° of the direction the openings face on average, never more than 5 cm below the
/// lowest opening, at any roll, under random light. `None` without a tube.
pub fn fixture_view(fixture: &RenderScene, seed: u64, index: u64) -> Option<DatasetView> {
    let mut rng =
        Xoshiro256PlusPlus::seed_from_u64(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let openings: Vec<Vector3<f64>> = (fixture.tubes.iter())
        .map(|t| t.base_from_tube.translation.vector)
        .collect();
    let facing: Vector3<f64> = (fixture.tubes.iter())
        .map(|t| -(t.base_from_tube.rotation * Vector3::z()))
        .sum();
    let normal = facing.try_normalize(1e-9)?;
    let lowest = openings.iter().map(|o| o.z).fold(f64::INFINITY, f64::min);
    let close = rng.random_bool(0.5);
    let look = if close || rng.random_bool(0.5) {
        openings[rng.random_range(0..openings.len())]
    } else {
        openings.iter().sum::<Vector3<f64>>() / openings.len() as f64
    };
    let distance = if close {
        rng.random_range(0.14..=0.35)
    } else {
        rng.random_range(0.35..=0.9)
    };
    let (e1, e2) = orthonormal_pair(&normal);
    let mut from = normal;
    for _ in 0..20 {
        let off = rng.random_range(0.0..=55f64.to_radians());
        let around = rng.random_range(0.0..TAU);
        from = normal * off.cos() + (e1 * around.cos() + e2 * around.sin()) * off.sin();
        if (look + from * distance).z >= lowest - 0.05 {
            break;
        }
    }
    let camera = aimed(&mut rng, look, from, distance);
    Some(DatasetView {
        scene: lit(&mut rng, fixture.tubes.clone(), fixture.boxes.clone()),
        camera,
    })
}

/// The labels of a rendered view: each pixel holds the 1-based index of the tube whose body
/// (first) and opening (second) it shows, 0 where there is none.
pub fn instance_labels(rendered: &Rendered) -> (GrayImage, GrayImage) {
    let label = |masks: &[GrayImage]| {
        let (w, h) = rendered.rgb.dimensions();
        GrayImage::from_fn(w, h, |x, y| {
            let id = masks.iter().position(|m| m.get_pixel(x, y)[0] > 0);
            Luma([id.map_or(0, |i| (i + 1) as u8)])
        })
    };
    (label(&rendered.body), label(&rendered.opening))
}

//! The collision world on parry3d: the robot's primitive shapes posed by FK, the enabled
//! self-collision pairs, and the static obstacles (scene, fixture, cavities as capped tubes).

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d_f64::math::Pose;
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;

use super::matrix::SelfCollisionMatrix;
use crate::platform::{Geometry, Obstacle};
use crate::robot::{Chain, Iso, Shape, fk_frames};

/// Wall segments of a tube obstacle.
const TUBE_SEGMENTS: usize = 16;

/// Converts our transform to parry's pose.
pub fn to_pose(iso: &Iso) -> Pose {
    Isometry3::from_parts(
        iso.translation,
        UnitQuaternion::from_rotation_matrix(&iso.rotation),
    )
    .into()
}

/// A parry shape for one of our primitives, inflated by `padding` (conservatively: boxes grow
/// by `padding` on every face, which contains the rounded Minkowski sum).
fn robot_shape(shape: &Shape, padding: f64) -> SharedShape {
    match shape {
        Shape::Cuboid { half } => {
            SharedShape::cuboid(half.x + padding, half.y + padding, half.z + padding)
        }
        Shape::Capsule {
            half_length,
            radius,
        } => SharedShape::capsule_z(*half_length, radius + padding),
        // parry's cylinder runs along y; ours along z: the pose is rotated where it is placed.
        Shape::Cylinder {
            half_length,
            radius,
        } => SharedShape::cylinder(half_length + padding, radius + padding),
        Shape::Sphere { radius } => SharedShape::ball(radius + padding),
    }
}

/// z-along-axis primitives that parry models along y get this extra rotation.
fn y_to_z() -> Iso {
    Iso::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)
}

/// A parry shape (with its pose in the obstacle frame) for an obstacle geometry.
pub fn obstacle_shape(geometry: &Geometry) -> (Iso, SharedShape) {
    match *geometry {
        Geometry::Box { size_m } => (
            Iso::identity(),
            SharedShape::cuboid(size_m[0] / 2.0, size_m[1] / 2.0, size_m[2] / 2.0),
        ),
        Geometry::Cylinder { radius_m, length_m } => {
            (y_to_z(), SharedShape::cylinder(length_m / 2.0, radius_m))
        }
        Geometry::Capsule { radius_m, length_m } => (
            Iso::identity(),
            SharedShape::capsule_z(length_m / 2.0, radius_m),
        ),
        Geometry::Sphere { radius_m } => (Iso::identity(), SharedShape::ball(radius_m)),
        Geometry::Tube {
            inner_radius_m,
            outer_radius_m,
            length_m,
        } => (
            Iso::identity(),
            tube(inner_radius_m, outer_radius_m, length_m),
        ),
    }
}

/// A capped tube: 16 wall boxes whose outer faces circumscribe the outer circle and whose inner
/// faces leave the aperture free, plus a bottom disk as thick as the wall.
fn tube(inner: f64, outer: f64, length: f64) -> SharedShape {
    let thickness = outer - inner;
    let half_width = outer * (std::f64::consts::PI / TUBE_SEGMENTS as f64).tan();
    let mid = (inner + outer) / 2.0;
    let mut parts: Vec<(Pose, SharedShape)> = (0..TUBE_SEGMENTS)
        .map(|k| {
            let angle = std::f64::consts::TAU * k as f64 / TUBE_SEGMENTS as f64;
            let pose = Iso::from_parts(
                nalgebra::Translation3::new(mid * angle.cos(), mid * angle.sin(), length / 2.0),
                nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), angle),
            );
            (
                to_pose(&pose),
                SharedShape::cuboid(thickness / 2.0, half_width, length / 2.0),
            )
        })
        .collect();
    let bottom = Iso::translation(0.0, 0.0, length + thickness / 2.0) * y_to_z();
    parts.push((
        to_pose(&bottom),
        SharedShape::cylinder(thickness / 2.0, outer),
    ));
    SharedShape::compound(parts)
}

/// One robot shape riding on a chain frame: as modelled (self-collision) and padded (scene).
#[derive(Clone)]
struct RobotPart {
    body: usize,
    frame: usize,
    frame_from_shape: Iso,
    shape: SharedShape,
    radius: f64,
    padded: SharedShape,
    padded_radius: f64,
}

/// One static obstacle, with its axis-aligned bounding box in the base frame for culling
/// (large boxes such as a table have useless bounding spheres).
#[derive(Clone)]
struct StaticPart {
    name: String,
    pose: Pose,
    min: Vector3<f64>,
    max: Vector3<f64>,
    shape: SharedShape,
}

impl StaticPart {
    /// Distance from a point to the bounding box (0 inside).
    #[inline]
    fn box_distance(&self, p: &Vector3<f64>) -> f64 {
        let d = (self.min - p).sup(&(p - self.max)).sup(&Vector3::zeros());
        d.norm()
    }
}

/// What a state collides with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Two robot links.
    SelfCollision {
        /// One link.
        a: String,
        /// The other.
        b: String,
    },
    /// A robot link and an obstacle.
    Obstacle {
        /// The link.
        link: String,
        /// The obstacle's name.
        obstacle: String,
    },
}

impl std::fmt::Display for Contact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Contact::SelfCollision { a, b } => write!(f, "{a} hits {b}"),
            Contact::Obstacle { link, obstacle } => write!(f, "{link} hits {obstacle}"),
        }
    }
}

/// The robot and its static surroundings, ready for queries.
#[derive(Clone)]
pub struct CollisionWorld {
    bodies: Vec<String>,
    parts: Vec<RobotPart>,
    self_pairs: Vec<(usize, usize)>,
    statics: Vec<StaticPart>,
    padding: f64,
    reach: Vec<f64>,
}

fn bounding_radius(shape: &SharedShape) -> f64 {
    shape.compute_local_bounding_sphere().radius()
}

impl CollisionWorld {
    /// Builds the world: every body of `chain`, the self-collision pairs the matrix leaves
    /// enabled, and the obstacles (in the base frame). `padding` inflates the robot against the
    /// scene; self-collision uses the shapes as modelled (as MoveIt's default of no self
    /// padding does: the shapes are already fitted conservatively).
    pub fn new(
        chain: &Chain,
        matrix: &SelfCollisionMatrix,
        obstacles: &[Obstacle],
        padding: f64,
    ) -> Self {
        let bodies: Vec<String> = chain.bodies.iter().map(|b| b.link.clone()).collect();
        let mut parts = Vec::new();
        for (index, body) in chain.bodies.iter().enumerate() {
            for (pose, shape) in &body.shapes {
                let pose = match shape {
                    Shape::Cylinder { .. } => pose * y_to_z(),
                    _ => *pose,
                };
                let padded = robot_shape(shape, padding);
                let shape = robot_shape(shape, 0.0);
                parts.push(RobotPart {
                    body: index,
                    frame: body.frame,
                    frame_from_shape: pose,
                    radius: bounding_radius(&shape),
                    shape,
                    padded_radius: bounding_radius(&padded),
                    padded,
                });
            }
        }
        let mut self_pairs = Vec::new();
        for i in 0..parts.len() {
            for j in i + 1..parts.len() {
                let (a, b) = (&parts[i], &parts[j]);
                // Bodies on adjacent frames meet at their joint: never checked (MoveIt's
                // `Adjacent` rule, applied even without a matrix).
                if a.body != b.body
                    && a.frame.abs_diff(b.frame) > 1
                    && matrix.enabled(&bodies[a.body], &bodies[b.body])
                {
                    self_pairs.push((i, j));
                }
            }
        }
        let reach = reach_bounds(chain, &parts);
        let mut world = Self {
            bodies,
            parts,
            self_pairs,
            statics: Vec::new(),
            padding,
            reach,
        };
        for obstacle in obstacles {
            world.add_obstacle(obstacle);
        }
        world
    }

    /// Adds a static obstacle (in the base frame).
    pub fn add_obstacle(&mut self, obstacle: &Obstacle) {
        let (local, shape) = obstacle_shape(&obstacle.geometry);
        let pose = to_pose(&(obstacle.base_from_shape * local));
        let aabb = shape.compute_aabb(&pose);
        self.statics.push(StaticPart {
            name: obstacle.name.clone(),
            pose,
            min: Vector3::new(aabb.mins.x, aabb.mins.y, aabb.mins.z),
            max: Vector3::new(aabb.maxs.x, aabb.maxs.y, aabb.maxs.z),
            shape,
        });
    }

    /// Removes the static obstacles named `name` (a perceived tube before its re-estimate).
    pub fn remove_obstacle(&mut self, name: &str) {
        self.statics.retain(|s| s.name != name);
    }

    /// The padding the robot's shapes were inflated by.
    pub fn padding(&self) -> f64 {
        self.padding
    }

    /// Number of self-collision pairs checked.
    pub fn self_pair_count(&self) -> usize {
        self.self_pairs.len()
    }

    /// The first contact at the state whose chain frames are `frames`, or `None` when free.
    /// Bodies on the base frame never move and are not checked against the static scene.
    pub fn contact_at(&self, frames: &[Iso]) -> Option<Contact> {
        let world_of = |p: &RobotPart| frames[p.frame] * p.frame_from_shape;
        for &(i, j) in &self.self_pairs {
            let (a, b) = (&self.parts[i], &self.parts[j]);
            let (pa, pb) = (world_of(a), world_of(b));
            if (pa.translation.vector - pb.translation.vector).norm() > a.radius + b.radius {
                continue;
            }
            if intersects(&to_pose(&pa), &a.shape, &to_pose(&pb), &b.shape) {
                return Some(Contact::SelfCollision {
                    a: self.bodies[a.body].clone(),
                    b: self.bodies[b.body].clone(),
                });
            }
        }
        for part in self.parts.iter().filter(|p| p.frame > 0) {
            let pose = world_of(part);
            let mut parry_pose = None;
            for s in &self.statics {
                if s.box_distance(&pose.translation.vector) > part.padded_radius {
                    continue;
                }
                let pp = *parry_pose.get_or_insert_with(|| to_pose(&pose));
                if intersects(&pp, &part.padded, &s.pose, &s.shape) {
                    return Some(Contact::Obstacle {
                        link: self.bodies[part.body].clone(),
                        obstacle: s.name.clone(),
                    });
                }
            }
        }
        None
    }

    /// Whether bodies `a` and `b` (indices into the chain's bodies) intersect at `frames`.
    pub fn bodies_intersect(&self, frames: &[Iso], a: usize, b: usize) -> bool {
        let posed = |body: usize| {
            self.parts
                .iter()
                .filter(move |p| p.body == body)
                .map(move |p| (to_pose(&(frames[p.frame] * p.frame_from_shape)), &p.shape))
        };
        posed(a).any(|(pa, sa)| posed(b).any(|(pb, sb)| intersects(&pa, sa, &pb, sb)))
    }

    /// The first obstacle (other than `except`) that the sight line from `from` to `to`
    /// crosses, modelled as a capsule of `radius`.
    pub fn sight_blocked(
        &self,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
        radius: f64,
        except: &str,
    ) -> Option<String> {
        let a = parry3d_f64::math::Vector::new(from.x, from.y, from.z);
        let b = parry3d_f64::math::Vector::new(to.x, to.y, to.z);
        let sight = SharedShape::capsule(a, b, radius);
        let identity = Pose::IDENTITY;
        self.statics
            .iter()
            .filter(|s| s.name != except)
            .find(|s| intersects(&identity, &sight, &s.pose, &s.shape))
            .map(|s| s.name.clone())
    }

    /// The smallest distance from the moving robot (shapes as modelled) to any static obstacle
    /// at the state whose frames are given; `cap` stops the search early (pairs farther apart
    /// than `cap` by their bounding spheres are skipped, and `cap` is returned if all are).
    pub fn clearance_at(&self, frames: &[Iso], cap: f64) -> f64 {
        let mut best = cap;
        for part in self.parts.iter().filter(|p| p.frame > 0) {
            let pose = frames[part.frame] * part.frame_from_shape;
            let mut parry_pose = None;
            for s in &self.statics {
                let gap = s.box_distance(&pose.translation.vector) - part.radius;
                if gap >= best {
                    continue;
                }
                let pp = *parry_pose.get_or_insert_with(|| to_pose(&pose));
                let d = query::distance(&pp, &*part.shape, &s.pose, &*s.shape)
                    .map_or(0.0, |d| d.distance);
                best = best.min(d);
            }
        }
        best
    }

    /// How deep the state whose frames are given is in collision, m: the summed penetration
    /// depths of the enabled self-collision pairs (shapes as modelled) and of the moving
    /// shapes, padded, into the static obstacles; 0 exactly when [`Self::contact_at`] finds
    /// nothing. A hard term the search can descend (issue #14): deeper is worse, and a shallow
    /// graze is nearly free. Bounding spheres cull pairs first; an exact contact query runs only
    /// for pairs that intersect. Allocates nothing.
    pub fn penetration_at(&self, frames: &[Iso]) -> f64 {
        let world_of = |p: &RobotPart| frames[p.frame] * p.frame_from_shape;
        // The centre alone decides the bounding tests: no rotation product for culled pairs.
        let centre_of = |p: &RobotPart| {
            frames[p.frame].transform_point(&p.frame_from_shape.translation.vector.into())
        };
        let mut depth = 0.0;
        for &(i, j) in &self.self_pairs {
            let (a, b) = (&self.parts[i], &self.parts[j]);
            if (centre_of(a) - centre_of(b)).norm() > a.radius + b.radius {
                continue;
            }
            depth += penetration(
                &to_pose(&world_of(a)),
                &a.shape,
                &to_pose(&world_of(b)),
                &b.shape,
            );
        }
        for part in self.parts.iter().filter(|p| p.frame > 0) {
            let centre = centre_of(part).coords;
            let mut parry_pose = None;
            for s in &self.statics {
                if s.box_distance(&centre) > part.padded_radius {
                    continue;
                }
                let pp = *parry_pose.get_or_insert_with(|| to_pose(&world_of(part)));
                depth += penetration(&pp, &part.padded, &s.pose, &s.shape);
            }
        }
        depth
    }

    /// Whether an obstacle (in the base frame) intersects any static obstacle already in the
    /// world: the name of the first it meets (a tube through the table, issue #14).
    pub fn obstacle_hits(&self, obstacle: &Obstacle) -> Option<String> {
        let (local, shape) = obstacle_shape(&obstacle.geometry);
        let pose = to_pose(&(obstacle.base_from_shape * local));
        self.statics
            .iter()
            .find(|s| intersects(&pose, &shape, &s.pose, &s.shape))
            .map(|s| s.name.clone())
    }

    /// The first contact at joint values `q`, computing FK into `frames` (length `dof + 1`).
    pub fn contact(&self, chain: &Chain, q: &[f64], frames: &mut [Iso]) -> Option<Contact> {
        fk_frames(chain, q, frames);
        self.contact_at(frames)
    }

    /// A bound, valid in every configuration, on how far robot points move per radian of each
    /// joint: moving joint `i` by `δ` moves no point of the robot more than `reach()[i] · |δ|`.
    pub fn reach(&self) -> &[f64] {
        &self.reach
    }
}

/// Per joint, the largest distance from the joint's origin to any point of the shapes it moves,
/// as a sum of fixed link offsets (rotations do not change lengths).
fn reach_bounds(chain: &Chain, parts: &[RobotPart]) -> Vec<f64> {
    (0..chain.dof())
        .map(|i| {
            parts
                .iter()
                .filter(|p| p.frame > i)
                .map(|p| {
                    let links: f64 = chain.joints[i + 1..p.frame]
                        .iter()
                        .map(|j| j.origin.translation.vector.norm())
                        .sum();
                    links + p.frame_from_shape.translation.vector.norm() + p.padded_radius
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The penetration depth of two shapes, m (0 when they do not intersect). A pair that
/// intersects but whose depth parry cannot compute counts as 1 mm, so it is never free.
fn penetration(p1: &Pose, s1: &SharedShape, p2: &Pose, s2: &SharedShape) -> f64 {
    const UNKNOWN_DEPTH: f64 = 1e-3;
    if !intersects(p1, s1, p2, s2) {
        return 0.0;
    }
    match query::contact(p1, &**s1, p2, &**s2, 0.0) {
        Ok(Some(c)) => (-c.dist).max(UNKNOWN_DEPTH),
        _ => UNKNOWN_DEPTH,
    }
}

fn intersects(p1: &Pose, s1: &SharedShape, p2: &Pose, s2: &SharedShape) -> bool {
    // An unsupported pair cannot happen with our primitives; treat it as a collision to be safe.
    query::intersection_test(p1, &**s1, p2, &**s2).map_or(true, |r| r.intersecting)
}

//! The collision world of a mission: robot, self-collision matrix, platform scene, fixture and
//! every target's tube known so far.

use crate::collision::{CollisionWorld, MatrixError, SelfCollisionMatrix};
use crate::mission::Mission;
use crate::observe::Target;
use crate::platform::{Geometry, Obstacle};

/// The tube obstacle of a target (opening at the origin, axis along local +z).
pub fn tube_obstacle(id: &str, target: &Target) -> Obstacle {
    Obstacle {
        name: id.to_owned(),
        base_from_shape: target.frame(),
        geometry: Geometry::Tube {
            inner_radius_m: target.inner_radius,
            outer_radius_m: target.outer_radius,
            length_m: target.length,
        },
    }
}

/// The scene a mission plans in: platform and fixture obstacles, plus the tubes of the targets
/// whose pose is known from the spec.
pub fn mission_scene(mission: &Mission) -> Vec<Obstacle> {
    let mut scene = mission.platform.scene.clone();
    for task in mission.targets.iter().filter(|t| t.collide) {
        if let Some(target) = task.known_target() {
            scene.push(tube_obstacle(&task.id, &target));
        }
    }
    scene
}

/// The collision world of a mission.
///
/// # Errors
/// [`MatrixError`] when the robot's self-collision matrix cannot be read.
pub fn mission_world(mission: &Mission, scene: &[Obstacle]) -> Result<CollisionWorld, MatrixError> {
    let matrix = match &mission.robot.self_collision {
        Some(path) => SelfCollisionMatrix::load(path)?,
        None => SelfCollisionMatrix::default(),
    };
    Ok(CollisionWorld::new(
        &mission.robot.chain,
        &matrix,
        scene,
        mission.planner.padding,
    ))
}

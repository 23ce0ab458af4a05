//! A mission file's platforms: the whole mission for one with `platform`, one section each for
//! one with `platforms`. Checks that a file says one or the other.

use crate::dsl::{
    Anchor, ErrorKind, MissionSpec, ObstacleSpec, PlatformRef, PostureRef, RobotSpec, SourceFile,
    SpecError, TargetSpec,
};

/// One platform's part of a mission file, borrowed from the spec.
pub(super) struct Leg<'a> {
    /// JSON pointer of the part: `""` for a single-platform mission, `/platforms/<i>` else.
    pub at: String,
    /// The platform.
    pub platform: &'a PlatformRef,
    /// The robot overrides.
    pub robot: &'a RobotSpec,
    /// The survey posture.
    pub survey: Option<&'a PostureRef>,
    /// Obstacles added to the platform's scene.
    pub scene: &'a [ObstacleSpec],
    /// The targets.
    pub targets: &'a [TargetSpec],
}

/// The platforms of `spec`, or why the file names none or both ways.
pub(super) fn legs<'a>(
    spec: &'a MissionSpec,
    file: &SourceFile,
) -> Result<Vec<Leg<'a>>, Vec<SpecError>> {
    let error = |pointer: &str, message: &str, expected: &str| {
        SpecError::at(
            ErrorKind::Type,
            file,
            pointer,
            Anchor::Key,
            message,
            expected,
        )
    };
    if spec.platforms.is_empty() {
        let Some(platform) = &spec.platform else {
            return Err(vec![SpecError::at(
                ErrorKind::Type,
                file,
                "",
                Anchor::Value,
                "the mission names no platform",
                "`platform: <name>`, or `platforms:` with a section per platform",
            )]);
        };
        return Ok(vec![Leg {
            at: String::new(),
            platform,
            robot: &spec.robot,
            survey: spec.survey.as_ref(),
            scene: &spec.scene,
            targets: &spec.targets,
        }]);
    }
    let shared = [
        ("platform", spec.platform.is_some()),
        ("robot", spec.robot != RobotSpec::default()),
        ("survey", spec.survey.is_some()),
        ("scene", !spec.scene.is_empty()),
        ("targets", !spec.targets.is_empty()),
    ];
    if let Some((key, _)) = shared.iter().find(|(_, given)| *given) {
        return Err(vec![error(
            &format!("/{key}"),
            &format!("`{key}` is per platform in a mission with `platforms`"),
            &format!("`{key}` inside each section of `platforms`"),
        )]);
    }
    Ok(spec
        .platforms
        .iter()
        .enumerate()
        .map(|(i, section)| Leg {
            at: format!("/platforms/{i}"),
            platform: &section.platform,
            robot: &section.robot,
            survey: section.survey.as_ref(),
            scene: &section.scene,
            targets: &section.targets,
        })
        .collect())
}

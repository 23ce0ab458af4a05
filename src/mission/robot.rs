//! The robot section: the platform's robot with the mission's overrides, the URDF loaded into
//! a chain, the camera mount, the postures and the start state.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::checks::Checker;
use crate::dsl::{ErrorKind, PostureRef, RobotSpec, SourceFile, SpecError};
use crate::robot::{Intrinsics, RobotModel, UrdfError, load_chain};

/// A value with the file and node it came from.
pub struct Sourced<'a, T> {
    /// The value.
    pub value: &'a T,
    /// The file that gave it.
    pub file: &'a SourceFile,
    /// Its JSON pointer in that file.
    pub pointer: String,
}

impl<T> Sourced<'_, T> {
    /// The file and pointer the value came from.
    pub fn at(&self) -> (&SourceFile, &str) {
        (self.file, &self.pointer)
    }
}

/// One layer of robot settings: a robot section, its file and its pointer.
pub struct Layer<'a> {
    /// The section.
    pub spec: &'a RobotSpec,
    /// Its file.
    pub file: &'a SourceFile,
    /// Pointer of the section in the file (`/robot` or `/platform/robot`).
    pub pointer: String,
}

impl<'a> Layer<'a> {
    fn field<T>(
        &self,
        get: impl Fn(&'a RobotSpec) -> &'a Option<T>,
        name: &str,
    ) -> Option<Sourced<'a, T>> {
        get(self.spec).as_ref().map(|value| Sourced {
            value,
            file: self.file,
            pointer: format!("{}/{name}", self.pointer),
        })
    }
}

/// Resolves a path named in a file relative to that file's folder.
pub fn relative_to(file: &Path, path: &Path) -> PathBuf {
    if path.is_absolute() {
        return path.to_owned();
    }
    file.parent().unwrap_or(Path::new(".")).join(path)
}

/// The compiled robot section.
pub struct CompiledRobot {
    /// The robot.
    pub model: RobotModel,
    /// q0 (`None` when the start posture is invalid; its error is recorded).
    pub start: Option<Vec<f64>>,
    /// Every declared posture name, valid or not.
    pub declared: BTreeSet<String>,
}

impl CompiledRobot {
    /// The postures, for resolving references.
    pub fn postures(&self) -> Postures<'_> {
        Postures {
            valid: &self.model.postures,
            declared: &self.declared,
        }
    }
}

/// The robot with the start posture, or `None` when errors were recorded.
pub fn compile_robot(
    platform: &Layer<'_>,
    mission: &Layer<'_>,
    errors: &mut Vec<SpecError>,
) -> Option<CompiledRobot> {
    // The mission's value wins over the platform's, field by field.
    fn pick<'a, T>(
        mission: &Layer<'a>,
        platform: &Layer<'a>,
        get: impl Fn(&'a RobotSpec) -> &'a Option<T> + Copy,
        name: &str,
    ) -> Option<Sourced<'a, T>> {
        mission
            .field(get, name)
            .or_else(|| platform.field(get, name))
    }
    let missing = |errors: &mut Vec<SpecError>, name: &str, what: &str| {
        errors.push(
            SpecError::at(
                ErrorKind::Schema,
                platform.file,
                &platform.pointer,
                crate::dsl::Anchor::Key,
                format!("no `robot.{name}`: neither the platform nor the mission gives {what}"),
                format!("a robot section with `{name}`"),
            )
            .with_help(format!(
                "add `{name}` to the platform's or the mission's robot section"
            )),
        );
    };

    let urdf = pick(mission, platform, |r| &r.urdf, "urdf");
    let base = pick(mission, platform, |r| &r.base_link, "base_link");
    let tip = pick(mission, platform, |r| &r.tip_link, "tip_link");
    let mount = pick(mission, platform, |r| &r.tip_from_camera, "tip_from_camera");
    let camera = pick(mission, platform, |r| &r.camera, "camera");
    let start = pick(mission, platform, |r| &r.start, "start");
    let self_collision = pick(mission, platform, |r| &r.self_collision, "self_collision");
    for (present, name, what) in [
        (urdf.is_some(), "urdf", "the URDF"),
        (base.is_some(), "base_link", "the chain's base link"),
        (tip.is_some(), "tip_link", "the chain's tip link"),
        (mount.is_some(), "tip_from_camera", "the camera mount"),
        (start.is_some(), "start", "the start posture"),
    ] {
        if !present {
            missing(errors, name, what);
        }
    }
    let (urdf, base, tip, mount, start) = (urdf?, base?, tip?, mount?, start?);

    let urdf_path = relative_to(&urdf.file.path, urdf.value);
    let chain = match load_chain(&urdf_path, base.value, tip.value) {
        Ok(chain) => chain,
        Err(error) => {
            let ((file, pointer), kind) = match &error {
                UrdfError::Read { .. } if !urdf_path.exists() => {
                    (urdf.at(), ErrorKind::MissingFile)
                }
                UrdfError::UnknownLink { link, .. } if link == base.value => {
                    (base.at(), ErrorKind::UnknownName)
                }
                UrdfError::UnknownLink { .. } => (tip.at(), ErrorKind::UnknownName),
                _ => (urdf.at(), ErrorKind::Robot),
            };
            let message = match kind {
                ErrorKind::MissingFile => {
                    format!("URDF not found: tried `{}`", urdf_path.display())
                }
                _ => error.to_string(),
            };
            let expected = match kind {
                ErrorKind::MissingFile => "an existing URDF file",
                ErrorKind::UnknownName => "a link of the URDF",
                _ => "a URDF cylrun can use",
            };
            Checker { file, errors }.error(kind, pointer, message, expected);
            return None;
        }
    };

    let tip_from_camera = Checker {
        file: mount.file,
        errors,
    }
    .pose(&mount.pointer, mount.value);
    let intrinsics = match camera {
        Some(c) => {
            let mut check = Checker {
                file: c.file,
                errors,
            };
            check.problems(&c.pointer, c.value.validate());
            *c.value
        }
        None => Intrinsics::default(),
    };

    let mut postures = BTreeMap::new();
    let mut declared = BTreeSet::new();
    for layer in [platform, mission] {
        for (name, values) in &layer.spec.postures {
            let pointer = format!(
                "{}/postures/{}",
                layer.pointer,
                crate::dsl::escape_segment(name)
            );
            let mut check = Checker {
                file: layer.file,
                errors,
            };
            declared.insert(name.clone());
            match check.joints(&pointer, values, &chain) {
                Some(q) => {
                    postures.insert(name.clone(), q);
                }
                None => {
                    postures.remove(name);
                }
            }
        }
    }

    let known = Postures {
        valid: &postures,
        declared: &declared,
    };
    let start_q = resolve_posture(
        start.value,
        &known,
        &chain,
        start.file,
        &start.pointer,
        errors,
    );
    let self_collision = self_collision.and_then(|s| {
        let path = relative_to(&s.file.path, s.value);
        if path.exists() {
            return Some(path);
        }
        Checker {
            file: s.file,
            errors,
        }
        .error(
            ErrorKind::MissingFile,
            &s.pointer,
            format!(
                "self-collision matrix not found: tried `{}`",
                path.display()
            ),
            "an existing file",
        );
        None
    });
    let model = RobotModel {
        urdf: urdf_path,
        last_from_camera: chain.last_from_tip * tip_from_camera,
        chain,
        tip_from_camera,
        intrinsics,
        postures,
        self_collision,
    };
    Some(CompiledRobot {
        model,
        start: start_q,
        declared,
    })
}

/// The postures of a robot: the valid ones, and every declared name (an invalid posture has
/// its own error, so a reference to it adds none).
pub struct Postures<'a> {
    /// Valid postures.
    pub valid: &'a BTreeMap<String, Vec<f64>>,
    /// Every declared name.
    pub declared: &'a BTreeSet<String>,
}

/// A posture reference as joint values, with an error at `pointer` if it names nothing.
pub fn resolve_posture(
    reference: &PostureRef,
    postures: &Postures<'_>,
    chain: &crate::robot::Chain,
    file: &SourceFile,
    pointer: &str,
    errors: &mut Vec<SpecError>,
) -> Option<Vec<f64>> {
    let mut check = Checker { file, errors };
    match reference {
        PostureRef::Joints(values) => check.joints(pointer, values, chain),
        PostureRef::Named(name) => {
            let found = postures.valid.get(name).cloned();
            if found.is_none() && !postures.declared.contains(name) {
                let known: Vec<&str> = postures.declared.iter().map(String::as_str).collect();
                check.error_with_help(
                    ErrorKind::UnknownName,
                    pointer,
                    format!("unknown posture `{name}`"),
                    "a posture declared under robot.postures",
                    format!("postures: {}", known.join(", ")),
                );
            }
            found
        }
    }
}

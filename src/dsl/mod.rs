//! The mission DSL: serde types with JSON Schemas, unit parsing, loading with exact error
//! positions, and the rendering of spec errors.
//!
//! Input: YAML files (missions, platforms). Output: typed specs plus their sources, or every
//! error found, each pointing at its YAML node. Values are parsed to SI once, here.

mod chart;
mod common;
mod diagnostic;
mod load;
mod mission;
mod platform;
mod schema;
mod settings;
mod source_map;
mod units;

pub use chart::{ChartSpec, Layout, OptotypeSpec, ReadSpec};
pub use common::{GeometrySpec, ObstacleSpec, PoseSpec, PostureRef, RobotSpec};
pub use diagnostic::{
    Anchor, ErrorKind, SourceFile, SpecError, render_github, render_human, render_json,
};
pub use load::{Loaded, load_document, read_source};
pub use mission::{
    AcuitySpec, CaptureSourceSpec, CavitySpec, ExpectedSpec, FrameKind, GazeSpec, MissionSpec,
    ObservationSpec, PerceptionSourceSpec, PlatformRef, PoseSourceSpec, SourceSpec, StandoffSpec,
    TargetSpec, TruthSpec,
};
pub use platform::{AgentLimitsSpec, DriverSpec, LimitsSpec, PlatformSpec};
pub use schema::{
    CompiledSchema, SchemaError, load_mission_spec, load_platform_spec, mission_schema,
    platform_schema, schema_of,
};
pub use settings::{
    BenchSpec, CavityDims, DispatchSpec, ExecutionSpec, MaskFaultsSpec, PlannerSpec, RefineSpec,
    SolverSpec,
};
pub use source_map::{Place, SourceMap, escape_segment};
pub use units::{Angle, Length, UnitError};

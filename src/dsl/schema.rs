//! JSON Schemas generated from the spec types with schemars, and the validators built from them.
//!
//! The files in `schemas/` are these schemas, written by `cylrun schema`; a test fails when
//! they drift from the types.

use std::path::Path;
use std::sync::OnceLock;

use jsonschema::Validator;
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::diagnostic::{ErrorKind, SpecError};
use super::load::{Loaded, load_document};
use super::mission::MissionSpec;
use super::platform::PlatformSpec;

/// The JSON Schema of a type, as a JSON value.
pub fn schema_of<T: schemars::JsonSchema>() -> Value {
    serde_json::to_value(schemars::schema_for!(T)).unwrap_or(Value::Null)
}

/// A schema with its compiled validator.
pub struct CompiledSchema {
    /// The schema document.
    pub json: Value,
    /// The validator.
    pub validator: Validator,
}

/// A built-in schema that does not compile (a bug in cylrun, never the user's input).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the built-in schema does not compile: {reason}")]
pub struct SchemaError {
    /// The validator's message.
    pub reason: String,
}

fn compile(json: Value) -> Result<CompiledSchema, SchemaError> {
    let validator = jsonschema::validator_for(&json).map_err(|e| SchemaError {
        reason: e.to_string(),
    })?;
    Ok(CompiledSchema { json, validator })
}

/// The mission schema, compiled once.
pub fn mission_schema() -> Result<&'static CompiledSchema, SchemaError> {
    static SCHEMA: OnceLock<Result<CompiledSchema, SchemaError>> = OnceLock::new();
    SCHEMA
        .get_or_init(|| compile(schema_of::<MissionSpec>()))
        .as_ref()
        .map_err(Clone::clone)
}

/// The platform schema, compiled once.
pub fn platform_schema() -> Result<&'static CompiledSchema, SchemaError> {
    static SCHEMA: OnceLock<Result<CompiledSchema, SchemaError>> = OnceLock::new();
    SCHEMA
        .get_or_init(|| compile(schema_of::<PlatformSpec>()))
        .as_ref()
        .map_err(Clone::clone)
}

fn load_with<T: DeserializeOwned>(
    path: &Path,
    schema: Result<&'static CompiledSchema, SchemaError>,
) -> Result<Loaded<T>, Vec<SpecError>> {
    let schema = schema.map_err(|e| {
        vec![SpecError::file(
            ErrorKind::Schema,
            path,
            format!("internal error: {e}"),
        )]
    })?;
    load_document(path, &schema.validator, &schema.json)
}

/// Loads a mission file, checked against the mission schema.
///
/// # Errors
/// Every error found, each at its node.
pub fn load_mission_spec(path: &Path) -> Result<Loaded<MissionSpec>, Vec<SpecError>> {
    load_with(path, mission_schema())
}

/// Loads a platform file, checked against the platform schema.
///
/// # Errors
/// Every error found, each at its node.
pub fn load_platform_spec(path: &Path) -> Result<Loaded<PlatformSpec>, Vec<SpecError>> {
    load_with(path, platform_schema())
}

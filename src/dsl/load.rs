//! Loading one YAML document: read, map, check against the JSON Schema, deserialize.
//!
//! Order matters for the quality of the messages: the source map finds syntax errors and
//! non-finite numbers at their exact node; the JSON Schema then reports every structural error
//! at once, each at its node (serde stops at the first and loses positions inside untagged
//! enums); only a schema-clean document is deserialized into the serde types.

use std::path::Path;
use std::sync::Arc;

use jsonschema::error::ValidationErrorKind;
use jsonschema::{ValidationError, Validator};
use serde::de::DeserializeOwned;
use serde_json::Value;
use serde_saphyr::{NonFiniteFloatPolicy, options};

use super::diagnostic::{Anchor, ErrorKind, SourceFile, SpecError};
use super::source_map::{Place, SourceMap, escape_segment};

/// A deserialized document with the file it came from (kept for later error positions).
#[derive(Clone, Debug)]
pub struct Loaded<T> {
    /// The typed document.
    pub spec: T,
    /// The source, for errors found by later stages.
    pub file: SourceFile,
}

/// Reads a file; a missing or unreadable file is an error that names the path tried.
///
/// # Errors
/// [`ErrorKind::MissingFile`] when the file cannot be read.
pub fn read_source(path: &Path) -> Result<SourceFile, Box<SpecError>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Box::new(SpecError::file(
            ErrorKind::MissingFile,
            path,
            format!("cannot read `{}`: {e}", path.display()),
        ))
    })?;
    let text = Arc::new(text);
    let map = match SourceMap::build(&text) {
        Ok(map) => Arc::new(map),
        Err((place, message)) => {
            let file = SourceFile {
                path: path.to_owned(),
                text: text.clone(),
                map: Arc::new(SourceMap::default()),
            };
            return Err(Box::new(SpecError::at_place(
                ErrorKind::Syntax,
                &file,
                "",
                Some(place),
                format!("not valid YAML: {message}"),
                "valid YAML here",
            )));
        }
    };
    Ok(SourceFile {
        path: path.to_owned(),
        text,
        map,
    })
}

/// Loads a document of type `T` from `path`, checking it against `schema` first.
///
/// # Errors
/// Every error found, each pointing at its node.
pub fn load_document<T: DeserializeOwned>(
    path: &Path,
    schema: &Validator,
    schema_json: &Value,
) -> Result<Loaded<T>, Vec<SpecError>> {
    let file = read_source(path).map_err(|e| vec![*e])?;
    let (text, map) = (file.text.clone(), file.map.clone());
    let mut errors: Vec<SpecError> = map
        .non_finite()
        .iter()
        .map(|n| {
            SpecError::at(
                ErrorKind::NonFinite,
                &file,
                &n.pointer,
                Anchor::Value,
                format!("`{}` is not a finite number", n.text),
                "a finite number",
            )
        })
        .collect();
    let value: Value = match serde_saphyr::from_str_with_options(
        &text,
        options! { non_finite_float_policy: NonFiniteFloatPolicy::AsString },
    ) {
        Ok(v) => v,
        Err(e) => return Err(vec![saphyr_error(&file, &e)]),
    };
    if value.is_null() {
        return Err(vec![SpecError::at(
            ErrorKind::Schema,
            &file,
            "",
            Anchor::Value,
            "the document is empty",
            "a mapping",
        )]);
    }
    for error in schema.iter_errors(&value) {
        for e in schema_error(&file, schema_json, &error) {
            let shadowed = map
                .non_finite()
                .iter()
                .any(|n| e.pointer.starts_with(&n.pointer));
            if !shadowed {
                errors.push(e);
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let spec: T = serde_saphyr::from_str_with_options(
        &text,
        options! { non_finite_float_policy: NonFiniteFloatPolicy::PassThrough },
    )
    .map_err(|e| vec![saphyr_error(&file, &e)])?;
    Ok(Loaded { spec, file })
}

/// Converts a serde-saphyr error (syntax or type) into a spec error at its location.
fn saphyr_error(file: &SourceFile, error: &serde_saphyr::Error) -> SpecError {
    let bare = error.without_snippet();
    let place = bare.location().map(|loc| {
        let span = loc.span();
        let start = span
            .byte_offset()
            .map_or(0, |b| usize::try_from(b).unwrap_or(0));
        let len = span
            .byte_len()
            .map_or(0, |b| usize::try_from(b).unwrap_or(0));
        Place {
            bytes: start..start + len,
            line: usize::try_from(loc.line()).unwrap_or(0),
            column: usize::try_from(loc.column()).unwrap_or(0),
        }
    });
    let message = bare.to_string();
    let message = message
        .split(" at line ")
        .next()
        .unwrap_or(&message)
        .to_owned();
    let kind = if matches!(bare, serde_saphyr::Error::Message { .. }) {
        ErrorKind::Type
    } else {
        ErrorKind::Syntax
    };
    SpecError::at_place(kind, file, "", place, message, "")
}

/// The JSON type name of a value, for messages.
fn type_name(value: &Value) -> &'static str {
    match value {
        Value::Null => "nothing (null)",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "a mapping",
    }
}

/// The nearest `description` at or above a schema location.
fn schema_description(schema: &Value, schema_path: &str) -> Option<String> {
    let mut path = schema_path.to_owned();
    loop {
        if let Some(text) = schema
            .pointer(&path)
            .and_then(|node| node.get("description"))
            .and_then(Value::as_str)
        {
            let first = text
                .split(". ")
                .next()
                .unwrap_or(text)
                .trim_end_matches('.');
            let mut chars = first.chars();
            return Some(
                chars
                    .next()
                    .map(|c| c.to_lowercase().chain(chars).collect())
                    .unwrap_or_default(),
            );
        }
        let cut = path.rfind('/')?;
        path.truncate(cut);
    }
}

/// The property names allowed by the schema object that holds `additionalProperties`.
fn allowed_properties(schema: &Value, schema_path: &str) -> Vec<String> {
    let parent = schema_path.rsplit_once('/').map_or("", |(p, _)| p);
    schema
        .pointer(parent)
        .and_then(|node| node.get("properties"))
        .and_then(Value::as_object)
        .map(|props| props.keys().cloned().collect())
        .unwrap_or_default()
}

/// Converts one JSON Schema error into spec errors (several for a list of unknown keys).
fn schema_error(file: &SourceFile, schema: &Value, error: &ValidationError) -> Vec<SpecError> {
    let pointer = error.instance_path().to_string();
    let schema_path = error.schema_path().to_string();
    let expected = schema_description(schema, &schema_path).unwrap_or_default();
    let instance = error.instance();
    match error.kind() {
        ValidationErrorKind::AdditionalProperties { unexpected } => {
            let allowed = allowed_properties(schema, &schema_path);
            unexpected
                .iter()
                .map(|key| {
                    let child = format!("{pointer}/{}", escape_segment(key));
                    SpecError::at(
                        ErrorKind::Schema,
                        file,
                        &child,
                        Anchor::Key,
                        format!("unknown field `{key}`"),
                        "a known field",
                    )
                    .with_help(format!("fields here: {}", allowed.join(", ")))
                })
                .collect()
        }
        ValidationErrorKind::Required { property } => {
            let name = property.as_str().unwrap_or_default();
            vec![SpecError::at(
                ErrorKind::Schema,
                file,
                &pointer,
                Anchor::Key,
                format!("missing field `{name}`"),
                format!("a mapping with `{name}`"),
            )]
        }
        ValidationErrorKind::AnyOf { context } | ValidationErrorKind::OneOfNotValid { context }
            if !constants(context, &pointer).is_empty() =>
        {
            vec![SpecError::at(
                ErrorKind::Schema,
                file,
                &pointer,
                Anchor::Value,
                format!("unknown value {instance}"),
                format!("one of: {}", constants(context, &pointer).join(", ")),
            )]
        }
        ValidationErrorKind::AnyOf { context } | ValidationErrorKind::OneOfNotValid { context } => {
            match best_branch(context, &pointer) {
                Some(branch) => branch
                    .iter()
                    .flat_map(|e| schema_error(file, schema, e))
                    .collect(),
                None => vec![SpecError::at(
                    ErrorKind::Schema,
                    file,
                    &pointer,
                    Anchor::Value,
                    format!("unexpected {}", type_name(instance)),
                    expected,
                )],
            }
        }
        ValidationErrorKind::Pattern { .. } => vec![SpecError::at(
            ErrorKind::Schema,
            file,
            &pointer,
            Anchor::Value,
            format!("cannot read {instance}"),
            expected,
        )],
        // A wrong type, and every other schema error: the validator's own message.
        _ => vec![SpecError::at(
            ErrorKind::Schema,
            file,
            &pointer,
            Anchor::Value,
            error.to_string(),
            expected,
        )],
    }
}

/// When every branch of a failed `anyOf`/`oneOf` is a constant (a documented enum), the
/// constants; otherwise nothing.
fn constants(context: &[Vec<ValidationError<'static>>], pointer: &str) -> Vec<String> {
    let mut out = Vec::new();
    for branch in context {
        match branch.as_slice() {
            [e] if e.instance_path().to_string() == pointer => match e.kind() {
                ValidationErrorKind::Constant { expected_value } => {
                    out.push(
                        expected_value
                            .as_str()
                            .map_or_else(|| expected_value.to_string(), str::to_owned),
                    );
                }
                ValidationErrorKind::Enum { options } => {
                    let values = options.as_array().cloned().unwrap_or_default();
                    out.extend(
                        values
                            .iter()
                            .map(|v| v.as_str().map_or_else(|| v.to_string(), str::to_owned)),
                    );
                }
                _ => return Vec::new(),
            },
            _ => return Vec::new(),
        }
    }
    out
}

/// Of the branches of a failed `anyOf`, the one the author most likely meant: not a plain type
/// mismatch at the node itself, and with the most specific errors.
fn best_branch<'a>(
    context: &'a [Vec<ValidationError<'static>>],
    pointer: &str,
) -> Option<&'a Vec<ValidationError<'static>>> {
    let wrong_type = |branch: &Vec<ValidationError>| {
        branch.iter().all(|e| {
            matches!(e.kind(), ValidationErrorKind::Type { .. })
                && e.instance_path().to_string() == pointer
        })
    };
    context
        .iter()
        .filter(|branch| !branch.is_empty() && !wrong_type(branch))
        .min_by_key(|branch| {
            let depth = branch
                .iter()
                .map(|e| e.instance_path().to_string().len())
                .max()
                .unwrap_or(0);
            (usize::MAX - depth, branch.len())
        })
}

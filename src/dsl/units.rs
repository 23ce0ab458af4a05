//! Quantities with units, parsed once at load.
//!
//! A length or an angle in a spec is either a plain number in SI units (metres, radians) or
//! a string with a unit: `50 mm`, `0.15 rad`, `8.6 deg`. Inside cylrun every value is SI.

use std::borrow::Cow;
use std::fmt;

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Length units accepted in specs, with their factor to metres.
const LENGTH_UNITS: &[(&str, f64)] = &[("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("um", 1e-6)];

/// Angle units accepted in specs, with their factor to radians.
const ANGLE_UNITS: &[(&str, f64)] = &[
    ("rad", 1.0),
    ("mrad", 1e-3),
    ("deg", std::f64::consts::PI / 180.0),
];

/// The JSON Schema pattern of a number followed by one of `units`.
fn unit_pattern(units: &[(&str, f64)]) -> String {
    let names: Vec<&str> = units.iter().map(|(name, _)| *name).collect();
    format!(
        r"^\s*[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\s*({})\s*$",
        names.join("|")
    )
}

/// Parses `"<number> <unit>"` against a unit table; `None` when it does not parse.
fn parse_with_unit(text: &str, units: &[(&str, f64)]) -> Option<f64> {
    let text = text.trim();
    let split = text
        .char_indices()
        .find(|(_, c)| c.is_ascii_alphabetic() && *c != 'e' && *c != 'E')
        .map(|(i, _)| i)?;
    let (number, unit) = text.split_at(split);
    let factor = units
        .iter()
        .find(|(name, _)| *name == unit.trim())
        .map(|(_, f)| *f)?;
    let value: f64 = number.trim().parse().ok()?;
    Some(value * factor)
}

/// A length or angle on the command line that cannot be parsed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("expected {expected}")]
pub struct UnitError {
    /// What was expected, with an example and the units.
    pub expected: String,
}

macro_rules! quantity {
    ($name:ident, $units:expr, $what:literal, $si:literal, $example:literal) => {
        #[doc = concat!("A ", $what, " in ", $si, "; in YAML a number (", $si, ") or a string with a unit such as `", $example, "`.")]
        #[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default)]
        pub struct $name(pub f64);

        impl $name {
            #[doc = concat!("The value in ", $si, ".")]
            pub fn si(self) -> f64 {
                self.0
            }
        }

        impl std::str::FromStr for $name {
            type Err = UnitError;
            /// Parses `0.05` (SI) or a number with a unit, as on the command line.
            fn from_str(text: &str) -> Result<Self, UnitError> {
                text.trim()
                    .parse::<f64>()
                    .ok()
                    .or_else(|| parse_with_unit(text, $units))
                    .filter(|v| v.is_finite())
                    .map($name)
                    .ok_or_else(|| UnitError {
                        expected: format!(
                            concat!("a ", $what, " such as `", $example, "` (units: {})"),
                            $units.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                        ),
                    })
            }
        }

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.serialize_f64(self.0)
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                struct QuantityVisitor;
                impl Visitor<'_> for QuantityVisitor {
                    type Value = $name;
                    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                        write!(
                            f,
                            concat!("a ", $what, ": a number in ", $si, " or a string such as `", $example, "` (units: {})"),
                            $units.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                        )
                    }
                    fn visit_f64<E: de::Error>(self, v: f64) -> Result<$name, E> {
                        Ok($name(v))
                    }
                    fn visit_i64<E: de::Error>(self, v: i64) -> Result<$name, E> {
                        Ok($name(v as f64))
                    }
                    fn visit_u64<E: de::Error>(self, v: u64) -> Result<$name, E> {
                        Ok($name(v as f64))
                    }
                    fn visit_str<E: de::Error>(self, v: &str) -> Result<$name, E> {
                        parse_with_unit(v, $units)
                            .map($name)
                            .ok_or_else(|| E::invalid_value(de::Unexpected::Str(v), &self))
                    }
                }
                deserializer.deserialize_any(QuantityVisitor)
            }
        }

        impl JsonSchema for $name {
            fn schema_name() -> Cow<'static, str> {
                stringify!($name).into()
            }
            fn json_schema(_: &mut SchemaGenerator) -> Schema {
                json_schema!({
                    "description": concat!("A ", $what, ": a number in ", $si, ", or a string with a unit such as `", $example, "`."),
                    "anyOf": [
                        { "type": "number" },
                        { "type": "string", "pattern": unit_pattern($units) }
                    ]
                })
            }
        }
    };
}

quantity!(Length, LENGTH_UNITS, "length", "metres", "50 mm");
quantity!(Angle, ANGLE_UNITS, "angle", "radians", "8.6 deg");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_parse_with_and_without_units() {
        assert_eq!(parse_with_unit("50 mm", LENGTH_UNITS), Some(0.05));
        assert_eq!(parse_with_unit(" 5.5cm ", LENGTH_UNITS), Some(0.055));
        assert_eq!(parse_with_unit("1e2 mm", LENGTH_UNITS), Some(0.1));
        assert_eq!(parse_with_unit("-0.2 m", LENGTH_UNITS), Some(-0.2));
        assert_eq!(parse_with_unit("50", LENGTH_UNITS), None);
        assert_eq!(parse_with_unit("50 furlong", LENGTH_UNITS), None);
        assert_eq!(parse_with_unit("mm", LENGTH_UNITS), None);
    }

    #[test]
    fn angles_parse_in_degrees_and_radians() {
        let deg = parse_with_unit("8.6 deg", ANGLE_UNITS).unwrap_or(f64::NAN);
        assert!((deg - 8.6_f64.to_radians()).abs() < 1e-15);
        assert_eq!(parse_with_unit("0.15 rad", ANGLE_UNITS), Some(0.15));
        assert_eq!(parse_with_unit("150 mrad", ANGLE_UNITS), Some(0.15));
        assert_eq!(parse_with_unit("0.15 mm", ANGLE_UNITS), None);
    }

    #[test]
    fn schema_pattern_accepts_exactly_what_the_parser_accepts() {
        let re = regex_lite_match;
        for text in ["50 mm", "5.5cm", "1e2 mm", "-0.2 m", ".5 um"] {
            assert!(re(&unit_pattern(LENGTH_UNITS), text), "{text}");
            assert!(parse_with_unit(text, LENGTH_UNITS).is_some(), "{text}");
        }
        for text in ["50", "50 furlong", "mm", "5 m m"] {
            assert!(!re(&unit_pattern(LENGTH_UNITS), text), "{text}");
            assert!(parse_with_unit(text, LENGTH_UNITS).is_none(), "{text}");
        }
    }

    /// Matches through the JSON Schema validator itself, so the published pattern is what is tested.
    fn regex_lite_match(pattern: &str, text: &str) -> bool {
        let schema = serde_json::json!({ "type": "string", "pattern": pattern });
        jsonschema::is_valid(&schema, &serde_json::json!(text))
    }
}

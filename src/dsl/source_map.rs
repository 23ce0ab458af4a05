//! Where each node of a YAML document is: JSON pointer → byte range, line and column.
//!
//! Every error about a spec — from the YAML parser, from the JSON Schema, from the serde types
//! or from the semantic rules — names the node it is about by its JSON pointer
//! (`/targets/2/cavity/inner_diameter`); this map turns the pointer into a place in the file.
//! It is built from the parser's events, so it needs no intermediate tree with spans.

use std::collections::HashMap;
use std::ops::Range;

use granit_parser::{Event, Marker, Parser, ScalarStyle, ScanError, Span};

/// A place in the source: byte range plus 1-based line and column of its start.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Place {
    /// Byte range in the source text.
    pub bytes: Range<usize>,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
}

/// A recorded node: where its value is and, for mapping entries, where its key is.
#[derive(Clone, Debug)]
struct Node {
    value: Place,
    key: Option<Place>,
}

/// A non-finite float scalar (`.inf`, `-.inf`, `.nan`) seen in the document.
#[derive(Clone, Debug)]
pub struct NonFinite {
    /// JSON pointer of the node.
    pub pointer: String,
    /// The scalar as written.
    pub text: String,
}

/// JSON pointer → place, for one YAML document.
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    nodes: HashMap<String, Node>,
    non_finite: Vec<NonFinite>,
}

enum Frame {
    Map {
        pointer: String,
        key: Option<(String, Place)>,
    },
    Seq {
        pointer: String,
        next: usize,
    },
    /// A complex (non-scalar) mapping key: skipped, counting nested containers.
    Skip {
        depth: usize,
    },
}

/// Escapes one JSON pointer segment (RFC 6901).
pub fn escape_segment(segment: &str) -> String {
    segment.replace('~', "~0").replace('/', "~1")
}

fn place(text: &str, span: &Span) -> Place {
    let start = byte_of(text, &span.start);
    let end = byte_of(text, &span.end).max(start);
    Place {
        bytes: start..end,
        line: span.start.line(),
        column: span.start.col() + 1,
    }
}

fn byte_of(text: &str, marker: &Marker) -> usize {
    marker.byte_offset().unwrap_or_else(|| {
        text.char_indices()
            .nth(marker.index())
            .map_or(text.len(), |(i, _)| i)
    })
}

const NON_FINITE_SPELLINGS: &[&str] = &[
    ".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF", "-.inf", "-.Inf", "-.INF", ".nan", ".NaN",
    ".NAN",
];

impl SourceMap {
    /// Builds the map of the first document in `text`.
    ///
    /// # Errors
    /// The parser's scan error, with its marker, when the text is not YAML.
    pub fn build(text: &str) -> Result<Self, (Place, String)> {
        let mut map = SourceMap::default();
        let mut stack: Vec<Frame> = Vec::new();
        let mut root_done = false;
        for item in Parser::new_from_str(text) {
            let (event, span) = item.map_err(|e: ScanError| {
                let m = e.marker();
                let at = byte_of(text, m);
                (
                    Place {
                        bytes: at..at,
                        line: m.line(),
                        column: m.col() + 1,
                    },
                    e.info(),
                )
            })?;
            let is_start = matches!(
                event,
                Event::MappingStart { .. } | Event::SequenceStart { .. }
            );
            let is_node = is_start || matches!(event, Event::Scalar { .. } | Event::Alias { .. });
            match event {
                Event::MappingEnd { .. } | Event::SequenceEnd { .. } => {
                    map.close(&mut stack, text, &span);
                    continue;
                }
                Event::DocumentEnd { .. } => {
                    root_done = true;
                    continue;
                }
                _ if !is_node || root_done => continue,
                _ => {}
            }
            if let Some(Frame::Skip { depth }) = stack.last_mut() {
                if is_start {
                    *depth += 1;
                }
                continue;
            }
            let here = place(text, &span);
            // A scalar in key position names the next entry; anything else there is skipped.
            if let Some(Frame::Map { key, .. }) = stack.last_mut()
                && key.is_none()
            {
                match &event {
                    Event::Scalar { value, .. } => *key = Some((value.to_string(), here)),
                    _ if is_start => stack.push(Frame::Skip { depth: 1 }),
                    _ => *key = Some((String::new(), here)),
                }
                continue;
            }
            let (pointer, key_place) = match stack.last_mut() {
                None => (String::new(), None),
                Some(Frame::Map { pointer, key }) => match key.take() {
                    Some((name, key_place)) => (
                        format!("{pointer}/{}", escape_segment(&name)),
                        Some(key_place),
                    ),
                    None => continue,
                },
                Some(Frame::Seq { pointer, next }) => {
                    *next += 1;
                    (format!("{pointer}/{}", *next - 1), None)
                }
                Some(Frame::Skip { .. }) => continue,
            };
            if let Event::Scalar { value, style, .. } = &event
                && matches!(style, ScalarStyle::Plain { .. })
                && NON_FINITE_SPELLINGS.contains(&value.as_ref())
            {
                map.non_finite.push(NonFinite {
                    pointer: pointer.clone(),
                    text: value.to_string(),
                });
            }
            map.nodes.insert(
                pointer.clone(),
                Node {
                    value: here,
                    key: key_place,
                },
            );
            match event {
                Event::MappingStart { .. } => stack.push(Frame::Map { pointer, key: None }),
                Event::SequenceStart { .. } => stack.push(Frame::Seq { pointer, next: 0 }),
                _ => {}
            }
        }
        Ok(map)
    }

    fn close(&mut self, stack: &mut Vec<Frame>, text: &str, span: &Span) {
        match stack.pop() {
            Some(Frame::Skip { depth }) if depth > 1 => {
                stack.push(Frame::Skip { depth: depth - 1 })
            }
            Some(Frame::Skip { .. }) => {
                // The complex key is complete; its value follows under an unnamed entry.
                if let Some(Frame::Map { key, .. }) = stack.last_mut() {
                    *key = Some((String::new(), place(text, span)));
                }
            }
            Some(Frame::Map { pointer, .. } | Frame::Seq { pointer, .. }) => {
                if let Some(node) = self.nodes.get_mut(&pointer) {
                    let end = place(text, span).bytes.end;
                    node.value.bytes.end = node.value.bytes.end.max(end);
                }
            }
            None => {}
        }
    }

    /// The value at `pointer`, or its nearest recorded ancestor.
    pub fn value(&self, pointer: &str) -> Option<&Place> {
        self.nearest(pointer).map(|n| &n.value)
    }

    /// The key of the entry at `pointer` (falls back to its value, then to an ancestor).
    pub fn key(&self, pointer: &str) -> Option<&Place> {
        self.nearest(pointer)
            .map(|n| n.key.as_ref().unwrap_or(&n.value))
    }

    /// Whether a node exists exactly at `pointer`.
    pub fn contains(&self, pointer: &str) -> bool {
        self.nodes.contains_key(pointer)
    }

    /// The non-finite float scalars of the document.
    pub fn non_finite(&self) -> &[NonFinite] {
        &self.non_finite
    }

    fn nearest(&self, pointer: &str) -> Option<&Node> {
        let mut p = pointer;
        loop {
            if let Some(node) = self.nodes.get(p) {
                return Some(node);
            }
            let cut = p.rfind('/')?;
            p = &p[..cut];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str =
        "name: x\ntargets:\n  - id: a\n    cavity: {inner: 1, outer: .inf}\n  - id: \"b/c\"\n";

    #[test]
    fn pointers_resolve_to_lines_and_columns() {
        let map = SourceMap::build(DOC).unwrap_or_default();
        let at = |p: &str| map.value(p).map(|pl| (pl.line, pl.column));
        assert_eq!(at("/name"), Some((1, 7)));
        assert_eq!(at("/targets/0/id"), Some((3, 9)));
        assert_eq!(at("/targets/0/cavity/inner"), Some((4, 21)));
        assert_eq!(at("/targets/1/id"), Some((5, 9)));
        assert_eq!(map.key("/targets/0/cavity").map(|p| p.line), Some(4));
        assert_eq!(map.key("/targets/0/cavity").map(|p| p.column), Some(5));
        // Unknown children fall back to the nearest ancestor.
        assert_eq!(at("/targets/0/cavity/missing"), Some((4, 13)));
        assert!(map.contains("/targets/1"));
    }

    #[test]
    fn non_finite_scalars_are_recorded_by_pointer() {
        let map = SourceMap::build(DOC).unwrap_or_default();
        let found: Vec<&str> = map
            .non_finite()
            .iter()
            .map(|n| n.pointer.as_str())
            .collect();
        assert_eq!(found, ["/targets/0/cavity/outer"]);
    }

    #[test]
    fn scan_errors_carry_their_position() {
        let err = SourceMap::build("a: [1, 2\nb: 3\n").err();
        assert!(err.is_some_and(|(place, _)| place.line >= 1));
    }
}

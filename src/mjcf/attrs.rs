//! Located attribute access: every value read from MJCF keeps the byte offset
//! it came from (the element itself or the `<default>` class that supplied it),
//! so that any error can name the file, line and column.

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;
use roxmltree::{Document, Node};

use crate::error::Error;

/// Longest accepted list of numbers in one attribute: bounds allocation on
/// hostile input (no attribute of the subset needs more than 6).
const MAX_NUMBERS: usize = 16;

/// One attribute value and where it was written.
#[derive(Clone, Copy, Debug)]
pub struct Attr<'a> {
    /// The raw text.
    pub value: &'a str,
    /// Byte offset in the document.
    pub pos: usize,
    /// The attribute name.
    pub name: &'a str,
}

/// Attributes that a `<default>` class supplies for one element kind.
pub type ClassAttrs<'a> = HashMap<&'a str, Attr<'a>>;

/// The file being read, for locating errors.
pub struct Source<'a> {
    /// The path shown in errors.
    pub file: &'a Path,
    /// The parsed document.
    pub doc: &'a Document<'a>,
}

impl<'a> Source<'a> {
    /// An error located at byte offset `pos`.
    pub fn error_at(&self, pos: usize, message: impl Into<String>) -> Error {
        let p = self.doc.text_pos_at(pos);
        Error::Mjcf {
            file: self.file.to_path_buf(),
            line: p.row,
            column: p.col,
            message: message.into(),
        }
    }

    /// An error located at an element.
    pub fn error(&self, node: Node<'_, '_>, message: impl Into<String>) -> Error {
        self.error_at(node.range().start, message)
    }
}

/// An element's attributes, merged over those of its default class, checked
/// against the attributes the subset allows for it.
pub struct Element<'c, 'a> {
    own: HashMap<&'a str, Attr<'a>>,
    class: Option<&'c ClassAttrs<'a>>,
}

impl<'c, 'a> Element<'c, 'a> {
    /// Reads `node`'s attributes; any attribute outside `allowed` is an error.
    pub fn new(
        src: &Source<'a>,
        node: Node<'a, 'a>,
        allowed: &[&str],
        class: Option<&'c ClassAttrs<'a>>,
    ) -> Result<Self, Error> {
        let mut own = HashMap::new();
        for a in node.attributes() {
            let name = a.name();
            if !allowed.contains(&name) {
                return Err(src.error_at(
                    a.range().start,
                    format!(
                        "attribute '{name}' of <{}> is outside bodygen's MJCF subset; remove it (supported here: {})",
                        node.tag_name().name(),
                        allowed.join(", ")
                    ),
                ));
            }
            own.insert(
                name,
                Attr {
                    value: a.value(),
                    pos: a.range().start,
                    name,
                },
            );
        }
        Ok(Element { own, class })
    }

    /// The attribute from the element, else from its default class.
    pub fn get(&self, name: &str) -> Option<Attr<'a>> {
        self.own
            .get(name)
            .copied()
            .or_else(|| self.class.and_then(|c| c.get(name).copied()))
    }

    /// The attribute from the element only (no defaults).
    pub fn own(&self, name: &str) -> Option<Attr<'a>> {
        self.own.get(name).copied()
    }
}

/// Parses a whitespace-separated list of finite numbers, with between `min`
/// and `max` entries.
pub fn numbers(src: &Source<'_>, a: Attr<'_>, min: usize, max: usize) -> Result<Vec<f64>, Error> {
    let mut out = Vec::new();
    for token in a.value.split_ascii_whitespace() {
        if out.len() >= max.min(MAX_NUMBERS) {
            return Err(src.error_at(
                a.pos,
                format!(
                    "attribute '{}' has more than {max} numbers: \"{}\"",
                    a.name,
                    clip(a.value)
                ),
            ));
        }
        let x: f64 = token.parse().map_err(|_| {
            src.error_at(
                a.pos,
                format!(
                    "attribute '{}': \"{}\" is not a number",
                    a.name,
                    clip(token)
                ),
            )
        })?;
        if !x.is_finite() {
            return Err(src.error_at(
                a.pos,
                format!(
                    "attribute '{}': \"{}\" is not a finite number",
                    a.name,
                    clip(token)
                ),
            ));
        }
        out.push(x);
    }
    if out.len() < min {
        let expect = if min == max {
            format!("{min}")
        } else {
            format!("{min} to {max}")
        };
        return Err(src.error_at(
            a.pos,
            format!(
                "attribute '{}' needs {expect} numbers, got {}: \"{}\"",
                a.name,
                out.len(),
                clip(a.value)
            ),
        ));
    }
    Ok(out)
}

/// Exactly `N` numbers.
pub fn fixed<const N: usize>(src: &Source<'_>, a: Attr<'_>) -> Result<[f64; N], Error> {
    let v = numbers(src, a, N, N)?;
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(out)
}

/// One number.
pub fn scalar(src: &Source<'_>, a: Attr<'_>) -> Result<f64, Error> {
    Ok(fixed::<1>(src, a)?[0])
}

/// Three numbers as a vector.
pub fn vec3(src: &Source<'_>, a: Attr<'_>) -> Result<DVec3, Error> {
    Ok(DVec3::from_array(fixed::<3>(src, a)?))
}

/// A non-negative integer (contype, conaffinity).
pub fn bits(src: &Source<'_>, a: Attr<'_>) -> Result<u32, Error> {
    a.value.trim().parse().map_err(|_| {
        src.error_at(
            a.pos,
            format!(
                "attribute '{}': \"{}\" is not a non-negative integer",
                a.name,
                clip(a.value)
            ),
        )
    })
}

/// One of a fixed set of keywords.
pub fn keyword<'k>(src: &Source<'_>, a: Attr<'_>, choices: &[&'k str]) -> Result<&'k str, Error> {
    choices
        .iter()
        .copied()
        .find(|c| *c == a.value.trim())
        .ok_or_else(|| {
            src.error_at(
                a.pos,
                format!(
                    "attribute '{}': \"{}\" is not one of {}",
                    a.name,
                    clip(a.value),
                    choices.join(", ")
                ),
            )
        })
}

/// MJCF's tri-state `true | false | auto`, resolved against whether a range was given.
pub fn limited(
    src: &Source<'_>,
    a: Option<Attr<'_>>,
    has_range: bool,
    autolimits: bool,
) -> Result<bool, Error> {
    match a {
        None => Ok(has_range && autolimits),
        Some(a) => Ok(match keyword(src, a, &["true", "false", "auto"])? {
            "true" => true,
            "false" => false,
            _ => has_range && autolimits,
        }),
    }
}

/// At most 40 characters of a value, for error messages.
pub fn clip(s: &str) -> String {
    let mut out: String = s.chars().take(40).collect();
    if s.chars().count() > 40 {
        out.push('…');
    }
    out
}

//! A minimal element tree for small XML model files (Simox robots, MuJoCo MJCF): names,
//! attributes, text and byte offsets for error locations. Simox matches element and attribute
//! names case-insensitively, so the look-ups here do too; [`Elem::name`] and the attribute keys
//! keep the case as written. Nesting deeper than [`MAX_DEPTH`] is a [`SyntaxError`], so code
//! walking the tree recursively cannot overflow the stack.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// Deepest nesting accepted; Simox files are shallow, deeper input is rejected.
pub const MAX_DEPTH: usize = 128;

/// One element: its name, attributes in document order, child elements and text.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Elem {
    /// The element name as written (with any namespace prefix).
    pub name: String,
    /// `(key, value)` pairs in document order; values are unescaped and normalised.
    pub attributes: Vec<(String, String)>,
    /// Child elements in document order.
    pub children: Vec<Elem>,
    /// The text content (text and CDATA of this element, concatenated, unescaped).
    pub text: String,
    /// Byte offset of the start tag in the source.
    pub offset: usize,
}

impl Elem {
    /// The attribute `name`, matched case-insensitively.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    /// The first child element named `name` (case-insensitive).
    pub fn child(&self, name: &str) -> Option<&Elem> {
        self.children.iter().find(|c| c.is(name))
    }

    /// Whether the element is named `name` (case-insensitive).
    pub fn is(&self, name: &str) -> bool {
        self.name.eq_ignore_ascii_case(name)
    }
}

/// A syntax error with its byte offset.
#[derive(Debug)]
pub struct SyntaxError {
    /// Byte offset of the problem in the source, 0-based.
    pub offset: usize,
    /// What is wrong.
    pub message: String,
}

/// Parses a whole document and returns its root element.
pub fn parse(src: &str) -> Result<Elem, SyntaxError> {
    let mut reader = Reader::from_str(src);
    reader.config_mut().expand_empty_elements = true;
    reader.config_mut().check_end_names = true;
    let mut open: Vec<Elem> = Vec::new();
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| SyntaxError {
            offset: reader.error_position() as usize,
            message: e.to_string(),
        })?;
        match event {
            Event::Start(start) => {
                if open.len() >= MAX_DEPTH {
                    return Err(SyntaxError {
                        offset: before,
                        message: format!("nesting deeper than {MAX_DEPTH}"),
                    });
                }
                open.push(start_elem(&start, before)?);
            }
            Event::End(_) => {
                let done = open.pop().ok_or_else(|| SyntaxError {
                    offset: before,
                    message: "unmatched end tag".into(),
                })?;
                match open.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => return Ok(done),
                }
            }
            Event::Text(t) => push_text(&mut open, &t.xml10_content()),
            Event::CData(t) => push_text(&mut open, &t.xml10_content()),
            Event::GeneralRef(r) => push_text(&mut open, &resolve_reference(&r, before)?),
            Event::Eof => {
                let message = if open.is_empty() {
                    "no root element"
                } else {
                    "unexpected end of file"
                };
                return Err(SyntaxError {
                    offset: src.len(),
                    message: message.into(),
                });
            }
            _ => {}
        }
    }
}

fn start_elem(start: &BytesStart<'_>, offset: usize) -> Result<Elem, SyntaxError> {
    let name = start.name().as_ref().to_owned();
    let mut attributes = Vec::new();
    for attr in start.attributes() {
        let attr = attr.map_err(|e| SyntaxError {
            offset,
            message: format!("<{name}>: {e}"),
        })?;
        let key = attr.key.as_ref().to_owned();
        let value = attr
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|e| SyntaxError {
                offset,
                message: format!("<{name}> attribute `{key}`: {e}"),
            })?;
        attributes.push((key, value.into_owned()));
    }
    Ok(Elem {
        name,
        attributes,
        children: Vec::new(),
        text: String::new(),
        offset,
    })
}

fn push_text(open: &mut [Elem], text: &str) {
    if let Some(e) = open.last_mut() {
        e.text.push_str(text);
    }
}

fn resolve_reference(
    r: &quick_xml::events::BytesRef<'_>,
    offset: usize,
) -> Result<String, SyntaxError> {
    if let Ok(Some(c)) = r.resolve_char_ref() {
        return Ok(c.to_string());
    }
    let name: &str = r;
    match quick_xml::escape::resolve_predefined_entity(name) {
        Some(s) => Ok(s.to_owned()),
        None => Err(SyntaxError {
            offset,
            message: format!("unknown entity `&{name};`"),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_elements_attributes_and_text() {
        let root = parse("<?xml version='1.0'?><A x='1'><b Y=\"2\"/><File> a &amp; b </File></A>")
            .expect("parse");
        assert_eq!(root.name, "A");
        assert_eq!(root.attr("X"), Some("1"));
        assert_eq!(root.child("B").and_then(|b| b.attr("y")), Some("2"));
        assert_eq!(root.child("file").map(|f| f.text.as_str()), Some(" a & b "));
    }

    #[test]
    fn reports_syntax_errors_with_offsets() {
        let err = parse("<A><B></A>").expect_err("mismatched");
        assert!(err.offset > 0, "{err:?}");
        assert!(parse("").is_err());
        assert!(parse("<A>").is_err());
    }
}

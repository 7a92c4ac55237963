//! A small owned XML tree for content the typed model does not understand, kept verbatim. It
//! belongs to the motion model (unknown sensors, attributes, children); [`crate::xml`] reads and
//! writes it.

/// One XML element with its attributes and children in document order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct XmlElement {
    /// Tag name as written, with any namespace prefix (`mmm:Foo`).
    pub name: String,
    /// Attributes in document order, values unescaped.
    pub attributes: Vec<(String, String)>,
    /// Child elements, text, comments and CDATA sections in document order.
    pub children: Vec<XmlNode>,
}

/// Content of an element.
#[derive(Debug, Clone, PartialEq)]
pub enum XmlNode {
    /// A child element.
    Element(XmlElement),
    /// Character data, unescaped; whitespace-only runs between elements are dropped.
    Text(String),
    /// A comment, without its `<!--` and `-->`.
    Comment(String),
    /// A CDATA section's content, without `<![CDATA[` and `]]>`.
    CData(String),
}

impl XmlElement {
    /// An empty element named `name`, without attributes or children.
    pub fn new(name: impl Into<String>) -> Self {
        XmlElement {
            name: name.into(),
            ..Default::default()
        }
    }

    /// The value of the first attribute named `name` (exact, case-sensitive match), if any.
    pub fn attribute(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The child elements in document order, skipping text, comments and CDATA.
    pub fn elements(&self) -> impl Iterator<Item = &XmlElement> {
        self.children.iter().filter_map(|c| match c {
            XmlNode::Element(e) => Some(e),
            _ => None,
        })
    }

    /// The first child element named `name`, if any.
    pub fn child(&self, name: &str) -> Option<&XmlElement> {
        self.elements().find(|e| e.name == name)
    }

    /// Every child element named `name`, in document order.
    pub fn children_named<'a>(
        &'a self,
        name: &'a str,
    ) -> impl Iterator<Item = &'a XmlElement> + 'a {
        self.elements().filter(move |e| e.name == name)
    }

    /// All character data directly inside this element, concatenated.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for c in &self.children {
            if let XmlNode::Text(t) | XmlNode::CData(t) = c {
                s.push_str(t);
            }
        }
        s
    }
}

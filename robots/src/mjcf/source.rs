//! The MJCF document as one element tree: the main file parsed with [`mmm::dom`], `<include>`s
//! replaced by the children of the included files' `<mujoco>` roots, every element tagged with
//! its file for error messages.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use mmm::dom::{self, Elem};

use super::{MjcfError, MAX_INCLUDE_DEPTH};
use crate::FileError;

/// One element of the merged document.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Node {
    pub name: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Node>,
    /// Index into [`Document::files`].
    pub file: usize,
}

impl Node {
    /// The attribute `name` as written (MJCF attribute names are case-sensitive).
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The children named `name`.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

/// The merged document.
#[derive(Debug)]
pub(super) struct Document {
    /// File labels (paths as given, or `<string>`); element `file` indices point here.
    pub files: Vec<String>,
    /// The `<mujoco>` root.
    pub root: Node,
}

pub(crate) type ReadFn<'a> = dyn Fn(&Path) -> std::io::Result<Vec<u8>> + 'a;

/// The children of `node` with their element paths below `place`: `name[<name attribute>]`,
/// else `name[<index among the siblings of that name>]`, else just `name` for the only one.
pub(super) fn children_with_places<'a>(
    node: &'a Node,
    place: &'a str,
) -> impl Iterator<Item = (&'a Node, String)> + 'a {
    let mut totals: HashMap<&str, (usize, usize)> = HashMap::new();
    for child in &node.children {
        totals.entry(child.name.as_str()).or_default().0 += 1;
    }
    node.children.iter().map(move |child| {
        let (total, index) = match totals.get_mut(child.name.as_str()) {
            Some((total, seen)) => {
                *seen += 1;
                (*total, *seen - 1)
            }
            None => (1, 0),
        };
        let segment = match child.attr("name") {
            Some(name) => format!("{}[{name}]", child.name),
            None if total == 1 => child.name.clone(),
            None => format!("{}[{index}]", child.name),
        };
        (child, format!("{place}/{segment}"))
    })
}

struct Loader<'a> {
    files: Vec<String>,
    dir: Option<PathBuf>,
    read: &'a ReadFn<'a>,
}

impl Document {
    /// The file at `path` and its includes (relative to its folder), read through `read`.
    pub fn load(path: &Path, read: &ReadFn<'_>) -> Result<Document, MjcfError> {
        let label = path.display().to_string();
        let bytes = read(path).map_err(|source| FileError::Io {
            file: label.clone(),
            source,
        })?;
        let mut loader = Loader {
            files: vec![label],
            dir: Some(path.parent().unwrap_or(Path::new("")).to_path_buf()),
            read,
        };
        let root = loader.parse_root(&bytes, 0)?;
        let root = loader.merge(root, 0, 0, 1, "mujoco")?;
        Ok(Document {
            files: loader.files,
            root,
        })
    }

    /// A document from a string (no includes).
    pub fn from_str(xml: &str) -> Result<Document, MjcfError> {
        let read = |_: &Path| -> std::io::Result<Vec<u8>> { Ok(Vec::new()) };
        let mut loader = Loader {
            files: vec!["<string>".to_owned()],
            dir: None,
            read: &read,
        };
        let root = loader.parse_root(xml.as_bytes(), 0)?;
        let root = loader.merge(root, 0, 0, 1, "mujoco")?;
        Ok(Document {
            files: loader.files,
            root,
        })
    }

    /// The label of the file of `node`.
    pub fn file_of(&self, node: &Node) -> String {
        self.files.get(node.file).cloned().unwrap_or_default()
    }
}

impl Loader<'_> {
    /// Parses one file and checks that its root is `<mujoco>`.
    fn parse_root(&self, bytes: &[u8], file: usize) -> Result<Elem, MjcfError> {
        let label = self.files[file].clone();
        let text = String::from_utf8_lossy(bytes);
        let text = text.trim_end_matches(['\0', '\r', '\n', ' ', '\t']);
        let root = dom::parse(text).map_err(|e| FileError::Xml {
            file: label.clone(),
            offset: e.offset as u64,
            message: e.message,
        })?;
        if root.name != "mujoco" {
            return Err(FileError::wrong_root(&label, &root.name, "mujoco").into());
        }
        Ok(root)
    }

    /// `elem` as a [`Node`] of `file`, its includes spliced in. `depth` counts elements from the
    /// main root (bounded by [`dom::MAX_DEPTH`] over all files), `includes` the include nesting.
    fn merge(
        &mut self,
        elem: Elem,
        file: usize,
        includes: usize,
        depth: usize,
        place: &str,
    ) -> Result<Node, MjcfError> {
        if depth > dom::MAX_DEPTH {
            return Err(MjcfError::Include {
                file: self.files[file].clone(),
                place: place.to_owned(),
                problem: format!(
                    "elements nest deeper than {} (with the included files)",
                    dom::MAX_DEPTH
                ),
            });
        }
        let mut node = Node {
            name: elem.name,
            attributes: elem.attributes,
            children: Vec::new(),
            file,
        };
        let mut include_index = 0;
        for child in elem.children {
            if child.name == "include" {
                let child_place = format!("{place}/include[{include_index}]");
                include_index += 1;
                let spliced = self.include(&child, file, includes, depth, &child_place)?;
                node.children.extend(spliced);
            } else {
                let child_place = format!("{place}/{}", child.name);
                let merged = self.merge(child, file, includes, depth + 1, &child_place)?;
                node.children.push(merged);
            }
        }
        Ok(node)
    }

    /// The children of the `<mujoco>` root of the file an `<include>` names.
    fn include(
        &mut self,
        elem: &Elem,
        file: usize,
        includes: usize,
        depth: usize,
        place: &str,
    ) -> Result<Vec<Node>, MjcfError> {
        let error = |problem: String| MjcfError::Include {
            file: self.files[file].clone(),
            place: place.to_owned(),
            problem,
        };
        let name = elem
            .attributes
            .iter()
            .find(|(k, _)| k == "file")
            .map(|(_, v)| v.clone())
            .ok_or_else(|| error("<include> without `file`".into()))?;
        let Some(dir) = &self.dir else {
            return Err(error(format!(
                "cannot include `{name}` in a model read from a string (no folder to find it in)"
            )));
        };
        if includes >= MAX_INCLUDE_DEPTH {
            return Err(error(format!(
                "including `{name}` nests includes deeper than {MAX_INCLUDE_DEPTH} (a cycle?)"
            )));
        }
        let path = dir.join(&name);
        let bytes = (self.read)(&path).map_err(|e| {
            error(format!(
                "cannot read included file `{}`: {e}",
                path.display()
            ))
        })?;
        self.files.push(path.display().to_string());
        let included = self.files.len() - 1;
        let root = self.parse_root(&bytes, included)?;
        let mut out = Vec::with_capacity(root.children.len());
        for child in root.children {
            if child.name == "include" {
                let nested = self.include(&child, included, includes + 1, depth, place)?;
                out.extend(nested);
            } else {
                let child_place = format!("{place}/{}", child.name);
                out.push(self.merge(child, included, includes + 1, depth + 1, &child_place)?);
            }
        }
        Ok(out)
    }
}

/// The name of the first element of an XML head (`None` when there is none or it is malformed).
pub(super) fn first_element(head: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(head);
    let mut reader = quick_xml::Reader::from_str(&text);
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(e)) | Ok(quick_xml::events::Event::Empty(e)) => {
                return Some(e.name().as_ref().to_owned())
            }
            Ok(quick_xml::events::Event::Eof) | Err(_) => return None,
            Ok(_) => {}
        }
    }
}

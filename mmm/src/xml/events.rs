//! A thin layer over quick-xml's slice reader: borrowed events, the stack of open elements (for
//! element paths in errors), problem collection with line and column, and a depth limit.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use crate::element::{XmlElement, XmlNode};
use crate::error::{Location, Problem, ProblemKind};

/// Deepest element nesting accepted; deeper input is rejected rather than risking the stack.
pub(crate) const MAX_DEPTH: usize = 256;

/// The UTF-8 encoding of U+FEFF, which some editors put before the XML declaration.
const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// Problems kept in full; further ones are counted but not stored.
const MAX_PROBLEMS: usize = 10_000;

/// One event, with text already unescaped.
pub(crate) enum Ev<'a> {
    Start(BytesStart<'a>),
    End,
    Text(Cow<'a, str>),
    CData(Cow<'a, str>),
    Comment(Cow<'a, str>),
    /// End of input, or a fatal syntax error (already recorded).
    Stop,
}

/// A child element read by [`Events::simple_child`].
pub(crate) struct SimpleChild<'a> {
    /// The value of the one attribute asked for, if present.
    pub attribute: Option<&'a str>,
    pub text: &'a [u8],
}

/// An open element: its name, 1-based index among same-named siblings, where it starts.
struct Level<'a> {
    /// The name as input bytes (quick-xml has checked them; paths decode them only on a problem).
    name: &'a [u8],
    index: usize,
    start: usize,
    child_counts: Vec<(&'a [u8], usize)>,
}

/// The step of an element path that names a child of the root (`Motion[3]` in
/// `MMM/Motion[3]/Sensors`), kept beside each problem so a piece read on its own thread, which
/// counts the root's children from zero, can be renumbered once the pieces before it are known.
struct RootStep<'a> {
    name: &'a [u8],
    index: usize,
    /// Where the step is in the problem's element path.
    at: std::ops::Range<usize>,
}

/// Maps byte offsets to 1-based line and column, scanning forward incrementally.
struct LineIndex {
    offset: usize,
    line: usize,
    line_start: usize,
}

impl LineIndex {
    fn locate(&mut self, src: &[u8], offset: usize) -> (usize, usize) {
        let offset = offset.min(src.len());
        if offset < self.offset {
            *self = LineIndex {
                offset: 0,
                line: 1,
                line_start: 0,
            };
        }
        for (i, &b) in src[self.offset..offset].iter().enumerate() {
            if b == b'\n' {
                self.line += 1;
                self.line_start = self.offset + i + 1;
            }
        }
        self.offset = offset;
        let column = String::from_utf8_lossy(&src[self.line_start..offset])
            .chars()
            .count()
            + 1;
        (self.line, column)
    }
}

pub(crate) struct Events<'a> {
    src: &'a [u8],
    reader: Reader<&'a [u8]>,
    stack: Vec<Level<'a>>,
    /// Child counts of the document level (the root element's siblings).
    top_counts: Vec<(&'a [u8], usize)>,
    lines: LineIndex,
    file: Option<PathBuf>,
    pub problems: Vec<Problem>,
    /// The root-child step of each of `problems` (same length), for [`Events::merge_pieces`].
    root_steps: Vec<Option<RootStep<'a>>>,
    pub problem_count: usize,
    stopped: bool,
    seen_root: bool,
    /// Bytes consumed by `value_text` behind quick-xml's back (its positions lag by this much).
    skipped: usize,
    /// The element closed last, for problems found after its content was read.
    closed: Option<Level<'a>>,
    /// Pieces read by other readers were merged in (see [`Events::merge_pieces`]).
    merged_pieces: bool,
}

impl<'a> Events<'a> {
    pub fn new(src: &'a [u8], file: Option<&Path>) -> Self {
        // A UTF-8 byte order mark (editors on Windows write one) is not content: quick-xml would
        // report it as text before the root. Start after it; `skipped` keeps offsets absolute.
        let bom = if src.starts_with(UTF8_BOM) {
            UTF8_BOM.len()
        } else {
            0
        };
        Events {
            src,
            reader: configured_reader(&src[bom..]),
            stack: Vec::with_capacity(16),
            top_counts: Vec::new(),
            lines: LineIndex {
                offset: 0,
                line: 1,
                line_start: 0,
            },
            file: file.map(Path::to_path_buf),
            problems: Vec::new(),
            root_steps: Vec::new(),
            problem_count: 0,
            stopped: false,
            seen_root: false,
            skipped: bom,
            closed: None,
            merged_pieces: false,
        }
    }

    /// Byte offset in the input of the next unread byte.
    pub fn position(&self) -> usize {
        self.reader.buffer_position() as usize + self.skipped
    }

    /// Whether the element whose `Start` was just returned was written `<Name/>` (its `End`
    /// follows without reading input).
    pub fn just_opened_empty(&self) -> bool {
        self.src[..self.position().min(self.src.len())].ends_with(b"/>")
    }

    /// A reader of the same document starting at `start`, a `<` among the children of the open
    /// root element (the only element open here), as if everything before had been read: the root
    /// is on its stack, its children are counted from zero (see [`Events::merge_pieces`]).
    /// At a `<` between elements quick-xml keeps no state a fresh reader lacks.
    pub fn piece_at(&self, start: usize) -> Events<'a> {
        let src: &'a [u8] = self.src;
        let root = self.stack.first().map(|root| Level {
            name: root.name,
            index: root.index,
            start: root.start,
            child_counts: Vec::new(),
        });
        Events {
            src,
            reader: configured_reader(&src[start.min(src.len())..]),
            stack: root.into_iter().collect(),
            top_counts: Vec::new(),
            lines: LineIndex {
                offset: 0,
                line: 1,
                line_start: 0,
            },
            file: self.file.clone(),
            problems: Vec::new(),
            root_steps: Vec::new(),
            problem_count: 0,
            stopped: false,
            seen_root: true,
            skipped: start,
            closed: None,
            merged_pieces: false,
        }
    }

    /// Step forward to `offset`, a `<` among the children of the open root element, leaving the
    /// bytes before it to [`Events::piece_at`] readers; false (nothing done) if it is behind.
    pub fn skip_to(&mut self, offset: usize) -> bool {
        let Some(ahead) = offset.checked_sub(self.position()) else {
            return false;
        };
        let unread = self.reader.get_mut();
        if unread.len() < ahead {
            return false;
        }
        *unread = &unread[ahead..];
        self.skipped += ahead;
        self.closed = None;
        true
    }

    /// Put the problems of the pieces read by [`Events::piece_at`] readers (in document order,
    /// all of them before the place this reader skipped to at the time it held `mark` problems)
    /// where they belong, and renumber the root's children in every element path by the ones
    /// the pieces before counted. Afterwards the problems are exactly those of a serial read.
    pub fn merge_pieces(&mut self, mark: usize, pieces: Vec<Events<'a>>) {
        let mark = mark.min(self.problems.len());
        let own = (
            self.problems.split_off(mark),
            self.root_steps.split_off(mark),
        );
        let mut before: Vec<(&'a [u8], usize)> = Vec::new();
        for piece in pieces {
            self.problem_count += piece.problem_count;
            self.append_renumbered(piece.problems, piece.root_steps, &before);
            for &(name, count) in piece.stack.first().map_or(&[][..], |r| &r.child_counts) {
                match before.iter_mut().find(|(n, _)| *n == name) {
                    Some((_, c)) => *c += count,
                    None => before.push((name, count)),
                }
            }
        }
        self.append_renumbered(own.0, own.1, &before);
        self.merged_pieces = true;
    }

    /// Whether the document was read in pieces.
    pub fn read_in_pieces(&self) -> bool {
        self.merged_pieces
    }

    fn append_renumbered(
        &mut self,
        problems: Vec<Problem>,
        steps: Vec<Option<RootStep<'a>>>,
        before: &[(&'a [u8], usize)],
    ) {
        for (mut problem, step) in problems.into_iter().zip(steps) {
            if self.problems.len() >= MAX_PROBLEMS {
                return;
            }
            let step = step.map(|step| renumber(&mut problem.location.element_path, step, before));
            self.problems.push(problem);
            self.root_steps.push(step);
        }
    }

    /// The text of a value element whose `Start` was just returned, consuming the element, when it
    /// has the plain shape `<Name …>text</Name>` (no markup or references inside): the hot path of
    /// number lists, which then costs one event instead of three. `None` leaves everything as it
    /// was; read the content with [`Events::text`] then.
    pub fn value_text(&mut self) -> Option<&'a [u8]> {
        let src: &'a [u8] = self.src;
        let pos = self.position();
        // After a start tag; `<Name/>` (expanded into Start + End by quick-xml) takes the slow path.
        if src.get(pos.wrapping_sub(1)) != Some(&b'>') || self.just_opened_empty() {
            return None;
        }
        let rest = &src[pos..];
        let lt = memchr::memchr2(b'<', b'&', rest)?;
        if rest[lt] == b'&' {
            return None;
        }
        let text = &rest[..lt];
        let name = self.stack.last()?.name;
        let end = rest[lt..].strip_prefix(b"</")?.strip_prefix(name)?;
        let spaces = end.iter().take_while(|b| b.is_ascii_whitespace()).count();
        if end.get(spaces) != Some(&b'>') {
            return None;
        }
        let consumed = lt + 2 + name.len() + spaces + 1;
        let unread = self.reader.get_mut();
        if unread.as_ptr() != rest.as_ptr() || unread.len() < consumed {
            return None;
        }
        *unread = &unread[consumed..];
        self.skipped += consumed;
        self.closed = self.stack.pop();
        Some(text)
    }

    /// Read the next child of the current element straight from the input when it is exactly
    /// `<tag>text</tag>` or `<tag attr="value">text</tag>` (only white space before it; no
    /// references, tabs or newlines in the value; no markup in the text), the shape of almost every
    /// marker in real files. `None` consumes nothing: read the child through [`Events::next`].
    pub fn simple_child(&mut self, tag: &[u8], attr: &[u8]) -> Option<SimpleChild<'a>> {
        let src: &'a [u8] = self.src;
        let pos = self.position();
        let rest = &src[pos..];
        let lead = rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
        let after_name = rest[lead..].strip_prefix(b"<")?.strip_prefix(tag)?;
        let (attribute, content) = match after_name.first()? {
            b'>' => (None, &after_name[1..]),
            b' ' => {
                let value_and_rest = after_name[1..].strip_prefix(attr)?.strip_prefix(b"=\"")?;
                let quote = memchr::memchr(b'"', value_and_rest)?;
                let value = &value_and_rest[..quote];
                if value
                    .iter()
                    .any(|b| matches!(b, b'&' | b'<' | b'\t' | b'\n' | b'\r'))
                {
                    return None;
                }
                (
                    Some(std::str::from_utf8(value).ok()?),
                    value_and_rest[quote + 1..].strip_prefix(b">")?,
                )
            }
            _ => return None,
        };
        let lt = memchr::memchr2(b'<', b'&', content)?;
        if content[lt] != b'<' {
            return None;
        }
        let after = content[lt..]
            .strip_prefix(b"</")?
            .strip_prefix(tag)?
            .strip_prefix(b">")?;
        let consumed = rest.len() - after.len();
        let unread = self.reader.get_mut();
        if unread.as_ptr() != rest.as_ptr() || unread.len() < consumed {
            return None;
        }
        *unread = &unread[consumed..];
        self.skipped += consumed;
        let start = pos + lead;
        let name = &src[start + 1..start + 1 + tag.len()];
        let index = self.count_child(name);
        self.closed = Some(Level {
            name,
            index,
            start,
            child_counts: Vec::new(),
        });
        Some(SimpleChild {
            attribute,
            text: &content[..lt],
        })
    }

    /// Count a child of the innermost open element; returns its 1-based index among its namesakes.
    fn count_child(&mut self, name: &'a [u8]) -> usize {
        let counts = match self.stack.last_mut() {
            Some(parent) => &mut parent.child_counts,
            None => &mut self.top_counts,
        };
        match counts.iter_mut().find(|(n, _)| *n == name) {
            Some((_, c)) => {
                *c += 1;
                *c
            }
            None => {
                counts.push((name, 1));
                1
            }
        }
    }

    /// The input not yet read, for looking ahead without consuming it.
    pub fn rest(&self) -> &'a [u8] {
        let src: &'a [u8] = self.src;
        &src[self.position().min(src.len())..]
    }

    /// Current nesting depth (number of open elements).
    pub fn depth(&self) -> usize {
        self.stack.len()
    }

    /// The next event. After [`Ev::Stop`] every call returns `Stop` again.
    pub fn next(&mut self) -> Ev<'a> {
        if self.stopped {
            return Ev::Stop;
        }
        loop {
            let before = self.position();
            let event = match self.reader.read_event() {
                Ok(e) => e,
                Err(e) => {
                    let at = self.reader.error_position() as usize + self.skipped;
                    return self.fatal_at(at, ProblemKind::Syntax(e.to_string()));
                }
            };
            match event {
                Event::Start(start) => return self.open(start, before),
                Event::End(end) => {
                    let expected = self.stack.last().map(|l| l.name);
                    if expected != Some(end.name().as_ref().as_bytes()) {
                        let expected = expected.map(String::from_utf8_lossy).unwrap_or_default();
                        let kind = ProblemKind::Syntax(format!(
                            "expected </{expected}>, found </{}>",
                            end.name().as_ref()
                        ));
                        return self.fatal_at(before, kind);
                    }
                    self.closed = self.stack.pop();
                    return Ev::End;
                }
                Event::Text(t) => return Ev::Text(t.into_inner()),
                Event::CData(t) => return Ev::CData(t.into_inner()),
                Event::Comment(t) => return Ev::Comment(t.into_inner()),
                Event::GeneralRef(r) => match resolve_reference(&r) {
                    Some(s) => return Ev::Text(Cow::Owned(s)),
                    None => {
                        let kind = ProblemKind::Syntax(format!("unknown entity `&{};`", &*r));
                        return self.fatal_at(before, kind);
                    }
                },
                Event::Eof => {
                    if !self.stack.is_empty() {
                        return self.fatal_at(self.src.len(), ProblemKind::UnexpectedEof);
                    }
                    self.stopped = true;
                    return Ev::Stop;
                }
                // Expanded into Start + End by the configuration; stop rather than panic if not.
                Event::Empty(_) => {
                    return self.fatal_at(
                        before,
                        ProblemKind::Other("unexpanded empty element".into()),
                    )
                }
                Event::Decl(_) | Event::PI(_) | Event::DocType(_) => continue,
            }
        }
    }

    fn open(&mut self, start: BytesStart<'a>, offset: usize) -> Ev<'a> {
        if self.stack.len() >= MAX_DEPTH {
            return self.fatal_at(offset, ProblemKind::TooDeep(MAX_DEPTH));
        }
        if self.stack.is_empty() {
            if self.seen_root {
                let kind = ProblemKind::Syntax("more than one root element".into());
                return self.fatal_at(offset, kind);
            }
            self.seen_root = true;
        }
        let name = self.borrowed_name(&start, offset);
        let index = self.count_child(name);
        self.stack.push(Level {
            name,
            index,
            start: offset,
            child_counts: Vec::new(),
        });
        Ev::Start(start)
    }

    /// The element name as a slice of the input, which outlives the event (`offset` is the `<`).
    fn borrowed_name(&self, start: &BytesStart<'_>, offset: usize) -> &'a [u8] {
        let src: &'a [u8] = self.src;
        let name = start.name();
        let name = name.as_ref().as_bytes();
        match src.get(offset + 1..offset + 1 + name.len()) {
            Some(bytes) if bytes == name => bytes,
            _ => b"?",
        }
    }

    fn fatal_at(&mut self, offset: usize, kind: ProblemKind) -> Ev<'a> {
        self.problem_at(offset, kind);
        self.stopped = true;
        Ev::Stop
    }

    /// Whether a root element was opened.
    pub fn seen_root(&self) -> bool {
        self.seen_root
    }

    /// Whether a fatal error or the end of input was reached.
    pub fn stopped(&self) -> bool {
        self.stopped
    }

    /// Record a problem at the start of the innermost open element.
    pub fn problem(&mut self, kind: ProblemKind) {
        let offset = self.stack.last().map_or(0, |l| l.start);
        self.problem_at(offset, kind);
    }

    /// Record a problem in the element just closed (found after reading its content).
    pub fn problem_in_closed(&mut self, kind: ProblemKind) {
        let Some(closed) = self.closed.as_ref() else {
            return self.problem(kind);
        };
        let offset = closed.start;
        let path = path_of(self.stack.iter().chain(std::iter::once(closed)));
        self.record(offset, path, kind);
    }

    /// Record a problem at a byte offset, with the current element path.
    pub fn problem_at(&mut self, offset: usize, kind: ProblemKind) {
        let path = path_of(self.stack.iter());
        self.record(offset, path, kind);
    }

    fn record(
        &mut self,
        offset: usize,
        (element_path, root_step): (String, Option<RootStep<'a>>),
        kind: ProblemKind,
    ) {
        self.problem_count += 1;
        if self.problems.len() >= MAX_PROBLEMS {
            return;
        }
        self.root_steps.push(root_step);
        let (line, column) = self.lines.locate(self.src, offset);
        let location = Location {
            file: self.file.clone(),
            line,
            column,
            byte_offset: offset,
            element_path,
        };
        self.problems.push(Problem { location, kind });
    }

    /// Consume the rest of the current element (after its `Start`), ignoring content.
    pub fn skip(&mut self) {
        let depth = self.depth();
        while self.depth() >= depth {
            if let Ev::Stop = self.next() {
                return;
            }
        }
    }

    /// Consume the rest of the current element and return its character data (all text directly or
    /// indirectly inside it, borrowed when it is one chunk). Child elements are reported as problems.
    pub fn text(&mut self) -> Cow<'a, str> {
        let depth = self.depth();
        let mut text: Cow<'a, str> = Cow::Borrowed("");
        loop {
            match self.next() {
                Ev::Text(t) | Ev::CData(t) => {
                    if text.is_empty() {
                        text = t;
                    } else {
                        text.to_mut().push_str(&t);
                    }
                }
                Ev::Start(_) => {
                    let kind = ProblemKind::Other("unexpected element inside a value".into());
                    self.problem(kind);
                    self.skip();
                }
                Ev::End if self.depth() < depth => return text,
                Ev::End | Ev::Comment(_) => {}
                Ev::Stop => return text,
            }
        }
    }

    /// Capture the current element (whose `Start` was just returned) with everything inside it.
    pub fn capture(&mut self, start: &BytesStart<'a>) -> XmlElement {
        let mut open = vec![element_from_start(self, start)];
        loop {
            match self.next() {
                Ev::Start(s) => {
                    let e = element_from_start(self, &s);
                    open.push(e);
                }
                Ev::End => {
                    let done = open.pop().unwrap_or_default();
                    match open.last_mut() {
                        Some(parent) => parent.children.push(XmlNode::Element(done)),
                        None => return done,
                    }
                }
                Ev::Text(t) => {
                    if let Some(e) = open.last_mut() {
                        push_text(e, t);
                    }
                }
                Ev::CData(t) => {
                    if let Some(e) = open.last_mut() {
                        e.children.push(XmlNode::CData(t.into_owned()));
                    }
                }
                Ev::Comment(t) => {
                    if let Some(e) = open.last_mut() {
                        e.children.push(XmlNode::Comment(t.into_owned()));
                    }
                }
                Ev::Stop => {
                    // Fatal error inside: fold what was read so far.
                    while open.len() > 1 {
                        let child = open.pop().unwrap_or_default();
                        if let Some(parent) = open.last_mut() {
                            parent.children.push(XmlNode::Element(child));
                        }
                    }
                    return open.pop().unwrap_or_default();
                }
            }
        }
    }

    /// Attributes of a start tag, unescaped; malformed attributes are reported.
    pub fn attributes(&mut self, start: &BytesStart<'_>) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for attr in start.attributes() {
            match attr {
                Ok(a) => {
                    let key = a.key.as_ref().to_string();
                    match a.normalized_value(quick_xml::XmlVersion::Implicit1_0) {
                        Ok(v) => out.push((key, v.into_owned())),
                        Err(e) => {
                            self.problem(ProblemKind::Syntax(format!("attribute `{key}`: {e}")))
                        }
                    }
                }
                Err(e) => {
                    self.problem(ProblemKind::Syntax(format!("attribute: {e}")));
                    break;
                }
            }
        }
        out
    }
}

fn configured_reader(input: &[u8]) -> Reader<&[u8]> {
    let mut reader = Reader::from_reader(input);
    let config = reader.config_mut();
    config.expand_empty_elements = true;
    // End names are checked against our own stack (see `next`), which lets `value_text` step
    // over a value element without quick-xml seeing its end tag.
    config.check_end_names = false;
    config.trim_text(false);
    reader
}

/// The element path of `levels` (outermost first), with the step of the root's child.
fn path_of<'l, 'a: 'l>(
    mut levels: impl Iterator<Item = &'l Level<'a>>,
) -> (String, Option<RootStep<'a>>) {
    let mut path = String::new();
    if let Some(root) = levels.next() {
        push_step(&mut path, root.name, root.index);
    }
    let root_step = levels.next().map(|child| {
        path.push('/');
        let from = path.len();
        push_step(&mut path, child.name, child.index);
        RootStep {
            name: child.name,
            index: child.index,
            at: from..path.len(),
        }
    });
    for level in levels {
        path.push('/');
        push_step(&mut path, level.name, level.index);
    }
    (path, root_step)
}

/// One step of an element path: the name, and the index among same-named siblings when needed.
fn push_step(path: &mut String, name: &[u8], index: usize) {
    let name = String::from_utf8_lossy(name);
    path.push_str(&name);
    if index > 1 || always_indexed(&name) {
        path.push_str(&format!("[{index}]"));
    }
}

/// Rewrite the root-child step of `path` for the same-named children counted `before` it.
fn renumber<'a>(
    path: &mut String,
    step: RootStep<'a>,
    before: &[(&'a [u8], usize)],
) -> RootStep<'a> {
    let Some(&(_, earlier)) = before.iter().find(|(name, _)| *name == step.name) else {
        return step;
    };
    let index = step.index + earlier;
    let mut renamed = String::new();
    push_step(&mut renamed, step.name, index);
    path.replace_range(step.at.clone(), &renamed);
    RootStep {
        name: step.name,
        index,
        at: step.at.start..step.at.start + renamed.len(),
    }
}

/// List-like elements always carry their index in paths (`Motion[1]`), others only when repeated.
fn always_indexed(name: &str) -> bool {
    matches!(
        name,
        "Motion" | "Sensor" | "Measurement" | "MotionFrame" | "MarkerPosition" | "Joint"
    )
}

/// Text between elements that is only whitespace is layout, not content.
fn push_text(e: &mut XmlElement, t: Cow<'_, str>) {
    if t.trim().is_empty() {
        return;
    }
    if let Some(XmlNode::Text(prev)) = e.children.last_mut() {
        prev.push_str(&t);
    } else {
        e.children.push(XmlNode::Text(t.into_owned()));
    }
}

fn element_from_start(events: &mut Events<'_>, start: &BytesStart<'_>) -> XmlElement {
    XmlElement {
        name: start.name().as_ref().to_string(),
        attributes: events.attributes(start),
        children: Vec::new(),
    }
}

fn resolve_reference(r: &quick_xml::events::BytesRef<'_>) -> Option<String> {
    if r.is_char_ref() {
        return r.resolve_char_ref().ok().flatten().map(String::from);
    }
    let s = match &**r {
        "lt" => "<",
        "gt" => ">",
        "amp" => "&",
        "apos" => "'",
        "quot" => "\"",
        _ => return None,
    };
    Some(s.to_string())
}

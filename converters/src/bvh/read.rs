//! The BVH reader: a line-aware tokenizer and an explicit-stack parser of the hierarchy, then the
//! motion values. Tolerates CRLF, tabs, `.0083333`, joint names with spaces or colons, `{` on the
//! name line, several roots, and position channels on any joint.

use std::path::Path;

use super::{Bvh, BvhJoint, Channel, MAX_DEPTH};
use crate::error::{CaptureError, ParseError, Place};

/// Read a BVH file.
pub fn read(path: &Path) -> Result<Bvh, CaptureError> {
    let bytes = std::fs::read(path).map_err(|e| CaptureError::io(path, e))?;
    parse(&String::from_utf8_lossy(&bytes)).map_err(|e| e.in_file(path))
}

/// True when the first line starts with `HIERARCHY` (case-insensitive), as Blender requires.
pub fn sniff(first_line: &str) -> bool {
    let t = first_line.trim_start_matches('\u{feff}').trim_start();
    t.get(..9)
        .is_some_and(|h| h.eq_ignore_ascii_case("HIERARCHY"))
}

/// A whitespace-separated token and its 1-based line.
#[derive(Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    line: usize,
}

struct Tokens<'a> {
    all: Vec<Token<'a>>,
    next: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let mut all = Vec::new();
        let mut line = 1;
        // Lines end in \n, \r\n or a lone \r (old Mac exports, and Blender accepts them).
        for piece in text.split('\n') {
            let mut parts = 0;
            for (k, sub) in piece.split('\r').enumerate() {
                parts += 1;
                all.extend(sub.split_whitespace().map(|t| Token {
                    text: t,
                    line: line + k,
                }));
            }
            line += parts - usize::from(piece.ends_with('\r'));
        }
        Tokens { all, next: 0 }
    }

    fn peek(&self) -> Option<Token<'a>> {
        self.all.get(self.next).copied()
    }

    fn bump(&mut self) -> Option<Token<'a>> {
        let t = self.peek();
        self.next += t.is_some() as usize;
        t
    }

    /// The line of the last token (for errors at the end of the input).
    fn last_line(&self) -> usize {
        self.all.last().map_or(1, |t| t.line)
    }

    fn expect(&mut self, what: &str) -> Result<Token<'a>, ParseError> {
        self.bump().ok_or_else(|| {
            ParseError::new(
                Place::Line(self.last_line()),
                format!("unexpected end of file, expected {what}"),
            )
        })
    }

    fn keyword(&mut self, word: &str) -> Result<Token<'a>, ParseError> {
        let t = self.expect(word)?;
        if !t.text.eq_ignore_ascii_case(word) {
            return Err(at(t, format!("expected {word}, found {:?}", t.text)));
        }
        Ok(t)
    }

    fn number(&mut self, what: &str) -> Result<f64, ParseError> {
        let t = self.expect(what)?;
        parse_number(t, what)
    }

    /// The rest of `line` up to a `{`, joined with single spaces (a joint name).
    fn name_on(&mut self, line: usize) -> String {
        let mut parts = Vec::new();
        while let Some(t) = self.peek() {
            if t.line != line || t.text == "{" {
                break;
            }
            parts.push(t.text);
            self.next += 1;
        }
        parts.join(" ")
    }
}

fn at(t: Token<'_>, what: impl Into<String>) -> ParseError {
    ParseError::new(Place::Line(t.line), what)
}

fn parse_number(t: Token<'_>, what: &str) -> Result<f64, ParseError> {
    match t.text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(at(
            t,
            format!("expected a number ({what}), found {:?}", t.text),
        )),
    }
}

/// Parse BVH text (see [`read`]).
pub fn parse(text: &str) -> Result<Bvh, ParseError> {
    let mut tokens = Tokens::new(text);
    let first = tokens.expect("HIERARCHY")?;
    if !first
        .text
        .trim_start_matches('\u{feff}')
        .eq_ignore_ascii_case("HIERARCHY")
    {
        return Err(at(
            first,
            "not a BVH file: it does not start with HIERARCHY",
        ));
    }
    let joints = hierarchy(&mut tokens)?;
    let (frames, frame_time_s, values) = motion(&mut tokens, &joints)?;
    Ok(Bvh {
        joints,
        frame_time_s,
        frames,
        values,
    })
}

/// Joints until `MOTION`, depth-first.
fn hierarchy(tokens: &mut Tokens<'_>) -> Result<Vec<BvhJoint>, ParseError> {
    let mut joints: Vec<BvhJoint> = Vec::new();
    // Open joints: index of the joint whose `{ … }` we are in.
    let mut open: Vec<usize> = Vec::new();
    loop {
        let t = tokens.expect("ROOT, JOINT, End Site, } or MOTION")?;
        let word = t.text.to_ascii_lowercase();
        match word.as_str() {
            "root" | "joint" => {
                if word == "root" && !open.is_empty() {
                    return Err(at(t, "ROOT inside another joint"));
                }
                if word == "joint" && open.is_empty() {
                    return Err(at(t, "JOINT outside any ROOT"));
                }
                let name = tokens.name_on(t.line);
                if name.is_empty() {
                    return Err(at(t, format!("{} without a name", t.text)));
                }
                if open.len() >= MAX_DEPTH {
                    return Err(at(
                        t,
                        format!(
                            "joint {name:?} is nested more than {MAX_DEPTH} levels deep \
                             (the most this reader accepts)"
                        ),
                    ));
                }
                let joint = joint_body(tokens, name, open.last().copied(), false)?;
                joints.push(joint);
                open.push(joints.len() - 1);
            }
            "end" => {
                let site = tokens.expect("Site")?;
                if !site.text.eq_ignore_ascii_case("site") {
                    return Err(at(
                        site,
                        format!("expected End Site, found End {:?}", site.text),
                    ));
                }
                let Some(&parent) = open.last() else {
                    return Err(at(t, "End Site outside any joint"));
                };
                let name = format!("{}_End", joints[parent].name);
                let joint = joint_body(tokens, name, Some(parent), true)?;
                tokens.keyword("}")?;
                joints.push(joint);
            }
            "}" => {
                if open.pop().is_none() {
                    return Err(at(t, "unmatched }"));
                }
            }
            "motion" => {
                if let Some(&j) = open.last() {
                    return Err(at(
                        t,
                        format!("MOTION before joint {:?} is closed", joints[j].name),
                    ));
                }
                if joints.is_empty() {
                    return Err(at(t, "the hierarchy has no ROOT"));
                }
                return Ok(joints);
            }
            _ => {
                return Err(at(
                    t,
                    format!(
                        "expected ROOT, JOINT, End Site, }} or MOTION, found {:?}",
                        t.text
                    ),
                ))
            }
        }
    }
}

/// `{ OFFSET x y z [CHANNELS n …]` of a joint (an end site has no channels). The closing `}` is
/// left to the caller.
fn joint_body(
    tokens: &mut Tokens<'_>,
    name: String,
    parent: Option<usize>,
    end_site: bool,
) -> Result<BvhJoint, ParseError> {
    tokens.keyword("{")?;
    tokens.keyword("OFFSET")?;
    let offset = [
        tokens.number("OFFSET x")?,
        tokens.number("OFFSET y")?,
        tokens.number("OFFSET z")?,
    ];
    let mut channels = Vec::new();
    if !end_site
        && tokens
            .peek()
            .is_some_and(|t| t.text.eq_ignore_ascii_case("CHANNELS"))
    {
        tokens.bump();
        let count_token = tokens.expect("the channel count")?;
        let count = match count_token.text.parse::<usize>() {
            Ok(n) if n <= 6 => n,
            _ => {
                return Err(at(
                    count_token,
                    format!("channel count must be 0–6, found {:?}", count_token.text),
                ))
            }
        };
        for _ in 0..count {
            let c = tokens.expect("a channel name")?;
            let channel = Channel::parse(c.text)
                .ok_or_else(|| at(c, format!("unknown channel {:?} of joint {name:?}", c.text)))?;
            if channels.contains(&channel) {
                return Err(at(c, format!("channel {} twice in joint {name:?}", c.text)));
            }
            channels.push(channel);
        }
    }
    Ok(BvhJoint {
        name,
        parent,
        offset,
        channels,
        end_site,
    })
}

/// `Frames: N`, `Frame Time: dt` and frames × channels values.
fn motion(
    tokens: &mut Tokens<'_>,
    joints: &[BvhJoint],
) -> Result<(usize, f64, Vec<f64>), ParseError> {
    let frames_token = tokens.keyword("Frames:")?;
    let count = tokens.expect("the frame count")?;
    let frames = count.text.parse::<usize>().map_err(|_| {
        at(
            count,
            format!("expected a frame count, found {:?}", count.text),
        )
    })?;
    tokens.keyword("Frame")?;
    tokens.keyword("Time:")?;
    let frame_time_s = tokens.number("Frame Time")?;
    // Every time of the motion is a multiple of it: 0, negative or NaN would make them all 0 or NaN.
    if !(frame_time_s.is_finite() && frame_time_s > 0.0) {
        return Err(ParseError::new(
            Place::Line(frames_token.line + 1),
            format!("Frame Time {frame_time_s} is not a positive number of seconds"),
        ));
    }
    let per_frame: usize = joints.iter().map(|j| j.channels.len()).sum();
    let remaining = tokens.all.len() - tokens.next;
    // Without channels the frame count sizes nothing in the file, but it sizes the joint
    // positions computed later: refuse implausible counts instead of allocating them.
    if per_frame == 0 && frames > 100_000 {
        return Err(at(
            count,
            format!("{frames} frames but the hierarchy has no channels"),
        ));
    }
    let wanted = frames.saturating_mul(per_frame);
    let mut values = Vec::with_capacity(wanted.min(remaining));
    while let Some(t) = tokens.bump() {
        if values.len() == wanted {
            return Err(at(
                t,
                format!("more values than {frames} frames × {per_frame} channels"),
            ));
        }
        values.push(parse_number(t, "a channel value")?);
    }
    if values.len() < wanted {
        let complete = values.len() / per_frame.max(1);
        return Err(ParseError::new(
            Place::Line(tokens.last_line()),
            format!(
                "truncated motion: Frames: {frames} but only {complete} complete frames of \
                 {per_frame} values"
            ),
        ));
    }
    Ok((frames, frame_time_s, values))
}

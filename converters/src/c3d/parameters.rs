//! The C3D parameter section: groups and parameters in any order, walked by their offsets.

use super::processor::Processor;
use crate::error::{ParseError, Place};

/// The element type of a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    /// Characters, 1 byte each (stored size −1).
    Char,
    /// Bytes (stored size 1).
    Byte,
    /// 16-bit integers (stored size 2).
    Int16,
    /// 32-bit floats in the processor's format (stored size 4).
    Float,
}

impl DataType {
    fn from_size(s: i8) -> Option<DataType> {
        match s {
            -1 => Some(DataType::Char),
            1 => Some(DataType::Byte),
            2 => Some(DataType::Int16),
            4 => Some(DataType::Float),
            _ => None,
        }
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DataType::Char | DataType::Byte => 1,
            DataType::Int16 => 2,
            DataType::Float => 4,
        }
    }
}

/// A group record.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Positive group id (the file stores its negative).
    pub id: u8,
    /// Upper-cased name.
    pub name: String,
    /// The group's free-text description.
    pub description: String,
    /// Locked against editing (the file stores a negative name length).
    pub locked: bool,
}

/// A parameter record with its raw data (decoded on access with the file's processor).
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The id of the [`Group`] it belongs to.
    pub group_id: u8,
    /// Upper-cased name.
    pub name: String,
    /// The element type.
    pub data_type: DataType,
    /// Dimensions, FORTRAN order (first varies fastest); empty for a scalar.
    pub dims: Vec<usize>,
    /// The elements as stored, in the file's processor format.
    pub data: Vec<u8>,
    /// The parameter's free-text description.
    pub description: String,
    /// Locked against editing (the file stores a negative name length).
    pub locked: bool,
    /// File offset of the record, for error messages.
    pub offset: u64,
    proc: Processor,
}

impl Parameter {
    /// Numeric elements as `f64`: int16 signed, bytes unsigned, chars as their codes.
    pub fn numbers(&self) -> Vec<f64> {
        self.numbers_with(false)
    }

    /// Numeric elements with int16 read as **unsigned** (counts, `FORMAT UNSIGNED` offsets).
    pub fn unsigned(&self) -> Vec<f64> {
        self.numbers_with(true)
    }

    fn numbers_with(&self, unsigned: bool) -> Vec<f64> {
        let p = self.proc;
        match self.data_type {
            DataType::Char | DataType::Byte => self.data.iter().map(|&b| f64::from(b)).collect(),
            DataType::Int16 => self
                .data
                .chunks_exact(2)
                .map(|c| {
                    let v = p.u16([c[0], c[1]]);
                    if unsigned {
                        f64::from(v)
                    } else {
                        f64::from(v as i16)
                    }
                })
                .collect(),
            DataType::Float => self
                .data
                .chunks_exact(4)
                .map(|c| f64::from(p.f32([c[0], c[1], c[2], c[3]])))
                .collect(),
        }
    }

    /// The first element as a number (int16 unsigned: these are counts), `None` when empty.
    pub fn count_value(&self) -> Option<f64> {
        self.unsigned().first().copied()
    }

    /// The first element as a number (signed), `None` when empty.
    pub fn number(&self) -> Option<f64> {
        self.numbers().first().copied()
    }

    /// A char array as strings: dims `[len, n, …]` give n strings of len chars; blanks and NULs
    /// trimmed at the end (and leading blanks too: labels are matched trimmed).
    pub fn strings(&self) -> Vec<String> {
        if self.data_type != DataType::Char {
            return Vec::new();
        }
        let len = self.dims.first().copied().unwrap_or(self.data.len());
        if len == 0 {
            // No data sizes nothing here: the count comes from the dimensions alone, so bound it
            // (seven dimensions of 255 overflow, and would allocate without end).
            let n = self
                .dims
                .iter()
                .skip(1)
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .map_or(MAX_EMPTY_STRINGS, |n| n.min(MAX_EMPTY_STRINGS));
            return vec![String::new(); n];
        }
        self.data
            .chunks(len)
            .map(|c| {
                String::from_utf8_lossy(c)
                    .trim_matches([' ', '\0'])
                    .to_string()
            })
            .collect()
    }

    /// A char parameter as one string, trimmed.
    pub fn string(&self) -> String {
        String::from_utf8_lossy(&self.data)
            .trim_matches([' ', '\0'])
            .to_string()
    }
}

/// Most blank strings a zero-length char parameter stands for: as many as a C3D can have points.
const MAX_EMPTY_STRINGS: usize = 65535;

/// All groups and parameters of a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    /// The processor type, which decodes the parameters' data.
    pub processor: Processor,
    /// Every group, in file order.
    pub groups: Vec<Group>,
    /// Every parameter, in file order.
    pub params: Vec<Parameter>,
}

impl Parameters {
    /// The parameter `GROUP:NAME` (case-insensitive); the first one when a group repeats a name.
    pub fn get(&self, group: &str, name: &str) -> Option<&Parameter> {
        let ids: Vec<u8> = self
            .groups
            .iter()
            .filter(|g| g.name.eq_ignore_ascii_case(group))
            .map(|g| g.id)
            .collect();
        self.params
            .iter()
            .find(|p| ids.contains(&p.group_id) && p.name.eq_ignore_ascii_case(name))
    }

    /// Whether a group named `group` exists (case-insensitive).
    pub fn has_group(&self, group: &str) -> bool {
        self.groups
            .iter()
            .any(|g| g.name.eq_ignore_ascii_case(group))
    }

    /// `GROUP:NAME`, `NAME2`, `NAME3`… concatenated as strings (LABELS beyond 255 entries).
    pub fn strings_continued(&self, group: &str, name: &str) -> Vec<String> {
        self.continued(group, name)
            .flat_map(Parameter::strings)
            .collect()
    }

    /// `GROUP:NAME`, `NAME2`, … concatenated as numbers (SCALE, OFFSET beyond 255 channels).
    pub fn numbers_continued(&self, group: &str, name: &str, unsigned: bool) -> Vec<f64> {
        self.continued(group, name)
            .flat_map(|p| p.numbers_with(unsigned))
            .collect()
    }

    fn continued<'a>(
        &'a self,
        group: &'a str,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Parameter> + 'a {
        let first = self.get(group, name);
        let rest = (2..).map_while(move |i| self.get(group, &format!("{name}{i}")));
        first.into_iter().chain(rest)
    }

    /// Walk the section in `b`, which starts at file offset `base` with the 4-byte section header.
    /// `end` bounds the walk: a record that would run past it is an error; a link past it ends the
    /// section (some writers leave the last offset pointing into the data).
    pub fn parse(b: &[u8], base: u64, proc: Processor) -> Result<Parameters, ParseError> {
        let mut out = Parameters {
            processor: proc,
            groups: Vec::new(),
            params: Vec::new(),
        };
        let mut pos = 4usize;
        while pos + 2 <= b.len() {
            let name_len = b[pos] as i8;
            let id = b[pos + 1] as i8;
            if name_len == 0 || id == 0 {
                break;
            }
            let at = base + pos as u64;
            let rec = Record::parse(b, pos, at, proc)?;
            let next = rec.next;
            match rec.body {
                Body::Group(g) => out.groups.push(g),
                Body::Param(p) => out.params.push(p),
            }
            match next {
                None => break,
                Some(n) if n <= pos => {
                    let what = "record link points backwards: the parameter chain is broken";
                    return Err(ParseError::new(Place::Byte(at), what));
                }
                Some(n) => pos = n,
            }
        }
        Ok(out)
    }
}

struct Record {
    body: Body,
    /// Position of the next record; `None` after the last one (offset 0).
    next: Option<usize>,
}

enum Body {
    Group(Group),
    Param(Parameter),
}

/// A cursor over the section that turns running out of bytes into an error at the record.
struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    at: u64,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ParseError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| {
                ParseError::new(
                    Place::Byte(self.at),
                    format!("parameter record runs past the end of the section ({what})"),
                )
            })?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn u8(&mut self, what: &str) -> Result<u8, ParseError> {
        Ok(self.take(1, what)?[0])
    }
}

impl Record {
    fn parse(b: &[u8], pos: usize, at: u64, proc: Processor) -> Result<Record, ParseError> {
        let mut c = Cursor { b, pos, at };
        let name_len = c.u8("name length")? as i8;
        let id = c.u8("id")? as i8;
        let name_raw = c.take(usize::from(name_len.unsigned_abs()), "name")?;
        // Names are 7-bit ASCII: anything else means the chain has run into garbage (c3d.org
        // sample_18 links to a "group" named \0\x11\x1e…).
        if let Some(bad) = name_raw.iter().find(|b| !(0x20..0x7f).contains(*b)) {
            let kind = if id < 0 { "group" } else { "parameter" };
            let what = format!(
                "{kind} name contains byte 0x{bad:02x}: the parameter section is corrupt here"
            );
            return Err(ParseError::new(Place::Byte(at), what));
        }
        let name = String::from_utf8_lossy(name_raw)
            .trim()
            .to_ascii_uppercase();
        let link_pos = c.pos;
        let link = c.take(2, "offset")?;
        let offset = proc.i16([link[0], link[1]]);
        let next = (offset != 0)
            .then(|| link_pos as i64 + i64::from(offset))
            .map(|n| n.max(0) as usize);
        let locked = name_len < 0;
        let body = if id < 0 {
            let description = description(&mut c)?;
            Body::Group(Group {
                id: id.unsigned_abs(),
                name,
                description,
                locked,
            })
        } else {
            Body::Param(parameter(&mut c, id as u8, name, locked, proc)?)
        };
        Ok(Record { body, next })
    }
}

fn parameter(
    c: &mut Cursor<'_>,
    group_id: u8,
    name: String,
    locked: bool,
    proc: Processor,
) -> Result<Parameter, ParseError> {
    let at = c.at;
    let size = c.u8("element size")? as i8;
    let data_type = DataType::from_size(size).ok_or_else(|| {
        ParseError::new(
            Place::Byte(at),
            format!("parameter {name}: element size {size} is not -1, 1, 2 or 4"),
        )
    })?;
    let ndims = usize::from(c.u8("dimension count")?);
    let dims: Vec<usize> = c
        .take(ndims, "dimensions")?
        .iter()
        .map(|&d| usize::from(d))
        .collect();
    let bytes = dims
        .iter()
        .try_fold(data_type.size(), |n, &d| n.checked_mul(d));
    let bytes = bytes.ok_or_else(|| {
        ParseError::new(
            Place::Byte(at),
            format!("parameter {name}: dimensions overflow"),
        )
    })?;
    let data = c.take(bytes, "data")?.to_vec();
    // A few writers end the last record without a description byte.
    let description = if c.pos < c.b.len() {
        description(c)?
    } else {
        String::new()
    };
    Ok(Parameter {
        group_id,
        name,
        data_type,
        dims,
        data,
        description,
        locked,
        offset: at,
        proc,
    })
}

fn description(c: &mut Cursor<'_>) -> Result<String, ParseError> {
    let n = usize::from(c.u8("description length")?);
    // Descriptions are free text; a truncated one is not worth refusing the file for.
    let avail = n.min(c.b.len() - c.pos);
    Ok(String::from_utf8_lossy(c.take(avail, "description")?)
        .trim()
        .to_string())
}

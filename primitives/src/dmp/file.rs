//! The primitive file (`PRIM.json`) and the segments file (`SEGMENTS.json`): JSON, versioned.
//!
//! # `mmm-primitives`, version 1
//!
//! ```json
//! {
//!   "format": "mmm-primitives",
//!   "version": 1,
//!   "formulation": "2013",
//!   "basis_count": 50,
//!   "alpha_y": 25.0,
//!   "beta_y": 6.25,
//!   "final_phase": 0.01,
//!   "alpha_z": 4.605170185988091,
//!   "overlap": 0.8,
//!   "resample_hz": 100.0,
//!   "integration": { "method": "semi-implicit euler", "step_s": 0.001 },
//!   "duration_s": 3.77,
//!   "demonstrations": 1,
//!   "channels": [
//!     { "name": "BLNx_joint", "unit": "rad", "start": 0.1, "goal": 0.2, "start_velocity": 0.0,
//!       "weights": [0.0, "…"], "spread": [0.0, "…"] }
//!   ],
//!   "source": { "motion": "subject_id_4", "files": ["walk.xml"] }
//! }
//! ```
//!
//! - `formulation`: `2002` or `2013` (see [`super::Formulation`]).
//! - `basis_count` ≥ 2; `alpha_y`, `beta_y` > 0; `final_phase` and `overlap` in (0, 1);
//!   `alpha_z` = −ln(`final_phase`) is written for other readers and not read back.
//! - `resample_hz`: the rate demonstrations were resampled to before the regression, `null` for
//!   none. `integration.step_s`: the fixed Euler step of reproduction.
//! - `duration_s` > 0: the (mean) demonstration duration; `demonstrations` ≥ 1: how many.
//! - per channel: `name` (joint name, or marker label + `_x`/`_y`/`_z`), `unit` (`rad` or
//!   `mm`), `start` and `goal` in that unit, `start_velocity` in that unit per second, `weights` and `spread` (standard deviation over the
//!   demonstrations), `basis_count` numbers each. In the 2002 formulation the weights are per
//!   unit goal offset.
//! - `source`: any JSON object (the CLI writes the motion, files and subject); kept verbatim.
//!
//! # `mmm-segments`, version 1
//!
//! `{"format": "mmm-segments", "version": 1, "source": {…}, "thresholds": {…}, "segments": [{
//! "start_frame", "end_frame", "start_s", "end_s", "primitive": {…a primitive file…}}]}`; see
//! [`super::segment`] for the thresholds.
//!
//! The readers check every field and name the JSON path of the first bad one
//! (`$.channels[2].weights[7]`).

use serde_json::{json, Map, Value};

use super::{
    BasisCount, Channel, ChannelPrimitive, Formulation, Parameters, Primitive, Segment,
    Segmentation, Unit,
};

/// The `format` of a primitive file.
pub const FORMAT: &str = "mmm-primitives";
/// The `format` of a segments file.
pub const SEGMENTS_FORMAT: &str = "mmm-segments";
/// The version both files are written in, the only one read.
pub const VERSION: u64 = 1;
/// The `integration.method` written.
const METHOD: &str = "semi-implicit euler";

/// Why a primitive or segments file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PrimitiveFileError {
    /// Not JSON.
    #[error("not JSON: {message} (line {line}, column {column})")]
    Syntax {
        /// What the JSON parser said.
        message: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
    },
    /// A field is missing, of the wrong type or out of range.
    #[error("{path}: {message}")]
    Field {
        /// JSON path of the field (`$.channels[0].unit`).
        path: String,
        /// What is wrong.
        message: String,
    },
}

fn field_error(path: &str, message: impl Into<String>) -> PrimitiveFileError {
    PrimitiveFileError::Field {
        path: path.to_owned(),
        message: message.into(),
    }
}

impl Primitive {
    /// The primitive as a version-1 file; `source` is written as `source` when given.
    pub fn to_json(&self, source: Option<&Value>) -> Value {
        let p = &self.parameters;
        let channels: Vec<Value> = self
            .channels
            .iter()
            .map(|c| {
                json!({
                    "name": c.channel.name,
                    "unit": c.channel.unit.as_str(),
                    "start": c.start,
                    "goal": c.goal,
                    "start_velocity": c.start_velocity,
                    "weights": c.weights,
                    "spread": c.spread,
                })
            })
            .collect();
        let mut file = json!({
            "format": FORMAT,
            "version": VERSION,
            "formulation": p.formulation.as_str(),
            "basis_count": p.basis_count.resolve(self.duration_s),
            "alpha_y": p.alpha_y,
            "beta_y": p.beta_y,
            "final_phase": p.final_phase,
            "alpha_z": super::phase_constant(p.final_phase),
            "overlap": p.overlap,
            "resample_hz": p.resample_hz,
            "integration": { "method": METHOD, "step_s": p.integration_step_s },
            "duration_s": self.duration_s,
            "demonstrations": self.demonstrations,
            "channels": channels,
        });
        if let Some(source) = source {
            file["source"] = source.clone();
        }
        file
    }
}

/// A primitive file read back: the primitive and its `source` object, if any.
pub fn read_primitive(bytes: &[u8]) -> Result<(Primitive, Option<Value>), PrimitiveFileError> {
    let value = parse(bytes)?;
    let file = Node::root(&value);
    header(&file, FORMAT)?;
    Ok((primitive(&file)?, source(&file)?))
}

/// A segments file read back.
pub fn read_segments(bytes: &[u8]) -> Result<Segmentation, PrimitiveFileError> {
    let value = parse(bytes)?;
    let file = Node::root(&value);
    header(&file, SEGMENTS_FORMAT)?;
    let thresholds = file.get("thresholds")?;
    let options = super::SegmentOptions {
        speed_fraction: thresholds.get("speed_fraction")?.fraction()?,
        min_duration_s: thresholds.get("min_duration_s")?.non_negative()?,
        smoothing_s: thresholds.get("smoothing_s")?.non_negative()?,
    };
    let segments = file
        .get("segments")?
        .items()?
        .into_iter()
        .map(|s| {
            let start_frame = s.get("start_frame")?.count()?;
            let end_frame = s.get("end_frame")?.count()?;
            if end_frame <= start_frame {
                return Err(s.get("end_frame")?.error("must be after start_frame"));
            }
            let node = s.get("primitive")?;
            header(&node, FORMAT)?;
            Ok(Segment {
                start_frame,
                end_frame,
                start_s: s.get("start_s")?.number()?,
                end_s: s.get("end_s")?.number()?,
                primitive: primitive(&node)?,
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(Segmentation {
        options,
        segments,
        source: source(&file)?,
    })
}

impl Segmentation {
    /// The segmentation as a version-1 segments file.
    pub fn to_json(&self) -> Value {
        let segments: Vec<Value> = self
            .segments
            .iter()
            .map(|s| {
                json!({
                    "start_frame": s.start_frame,
                    "end_frame": s.end_frame,
                    "start_s": s.start_s,
                    "end_s": s.end_s,
                    "primitive": s.primitive.to_json(None),
                })
            })
            .collect();
        let mut file = json!({
            "format": SEGMENTS_FORMAT,
            "version": VERSION,
            "thresholds": {
                "speed_fraction": self.options.speed_fraction,
                "min_duration_s": self.options.min_duration_s,
                "smoothing_s": self.options.smoothing_s,
            },
            "segments": segments,
        });
        if let Some(source) = &self.source {
            file["source"] = source.clone();
        }
        file
    }
}

/// The fuzz target of both readers (`fuzz/fuzz_targets/primitives_json.rs`, and the smoke test
/// on stable): any bytes give a file or a typed error, a file read back writes the same file,
/// and a small one reproduces without panicking.
pub fn fuzz_target(data: &[u8]) {
    if let Ok((primitive, source)) = read_primitive(data) {
        let again = serde_json::to_vec(&primitive.to_json(source.as_ref()));
        let again = again.map(|bytes| read_primitive(&bytes));
        assert!(
            matches!(&again, Ok(Ok((p, _))) if *p == primitive),
            "a primitive file read back differs"
        );
        let small = primitive.duration_s <= 5.0
            && primitive.channels.len() <= 16
            && primitive.parameters.integration_step_s >= 1e-4
            && primitive.channels[0].weights.len() <= 100;
        if small {
            let _ = primitive.reproduce(&super::Reproduction {
                rate_hz: Some(20.0),
                ..super::Reproduction::default()
            });
        }
    }
    if let Ok(segments) = read_segments(data) {
        let again = serde_json::to_vec(&segments.to_json()).map(|bytes| read_segments(&bytes));
        assert!(
            matches!(&again, Ok(Ok(s)) if *s == segments),
            "a segments file read back differs"
        );
    }
}

fn parse(bytes: &[u8]) -> Result<Value, PrimitiveFileError> {
    serde_json::from_slice(bytes).map_err(|e| PrimitiveFileError::Syntax {
        message: e.to_string(),
        line: e.line(),
        column: e.column(),
    })
}

fn header(file: &Node, format: &str) -> Result<(), PrimitiveFileError> {
    let found = file.get("format")?.text()?;
    if found != format {
        return Err(file
            .get("format")?
            .error(format!("is {found:?}, expected {format:?}")));
    }
    let version = file.get("version")?.count()?;
    if version as u64 != VERSION {
        return Err(file.get("version")?.error(format!(
            "version {version} is not known (this reader reads {VERSION})"
        )));
    }
    Ok(())
}

fn source(file: &Node) -> Result<Option<Value>, PrimitiveFileError> {
    match file.value.get("source") {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Object(o)) => Ok(Some(Value::Object(o.clone()))),
        Some(_) => Err(file.get("source")?.error("must be an object")),
    }
}

fn primitive(file: &Node) -> Result<Primitive, PrimitiveFileError> {
    let formulation = file.get("formulation")?;
    let name = formulation.text()?;
    let formulation = Formulation::from_name(name)
        .ok_or_else(|| formulation.error(format!("{name:?} is neither \"2002\" nor \"2013\"")))?;
    let basis_count = file.get("basis_count")?.count()?;
    let resample = file.get("resample_hz")?;
    let parameters = Parameters {
        formulation,
        basis_count: BasisCount::Fixed(basis_count),
        alpha_y: file.get("alpha_y")?.number()?,
        beta_y: file.get("beta_y")?.number()?,
        final_phase: file.get("final_phase")?.number()?,
        overlap: file.get("overlap")?.number()?,
        resample_hz: match resample.value {
            Value::Null => None,
            _ => Some(resample.number()?),
        },
        integration_step_s: file.get("integration")?.get("step_s")?.number()?,
    };
    if let Err(super::DmpError::Parameter { name, why, .. }) = parameters.check() {
        let at = match name {
            "integration_step_s" => "$.integration.step_s".to_owned(),
            _ => format!("{}.{name}", file.path),
        };
        return Err(field_error(&at, why));
    }
    let duration = file.get("duration_s")?;
    let duration_s = duration.number()?;
    if duration_s <= 0.0 {
        return Err(duration.error("must be above 0"));
    }
    let demonstrations = file.get("demonstrations")?.count()?;
    let channels = file
        .get("channels")?
        .items()?
        .into_iter()
        .map(|c| channel(&c, basis_count))
        .collect::<Result<Vec<_>, _>>()?;
    if channels.is_empty() {
        return Err(file.get("channels")?.error("holds no channel"));
    }
    Ok(Primitive {
        parameters,
        duration_s,
        demonstrations: demonstrations.max(1),
        channels,
    })
}

fn channel(node: &Node, basis_count: usize) -> Result<ChannelPrimitive, PrimitiveFileError> {
    let unit_node = node.get("unit")?;
    let unit_name = unit_node.text()?;
    let unit = Unit::from_name(unit_name)
        .ok_or_else(|| unit_node.error(format!("{unit_name:?} is neither \"rad\" nor \"mm\"")))?;
    let numbers = |key: &str| -> Result<Vec<f64>, PrimitiveFileError> {
        let list = node.get(key)?;
        let items = list.items()?;
        if items.len() != basis_count {
            return Err(list.error(format!(
                "{} numbers, basis_count is {basis_count}",
                items.len()
            )));
        }
        items.iter().map(Node::number).collect()
    };
    Ok(ChannelPrimitive {
        channel: Channel {
            name: node.get("name")?.text()?.to_owned(),
            unit,
        },
        start: node.get("start")?.number()?,
        goal: node.get("goal")?.number()?,
        start_velocity: node.get("start_velocity")?.number()?,
        weights: numbers("weights")?,
        spread: numbers("spread")?,
    })
}

/// A JSON value with its path, for errors that say where.
struct Node<'a> {
    value: &'a Value,
    path: String,
}

impl<'a> Node<'a> {
    fn root(value: &'a Value) -> Node<'a> {
        Node {
            value,
            path: "$".to_owned(),
        }
    }

    fn error(&self, message: impl Into<String>) -> PrimitiveFileError {
        field_error(&self.path, message)
    }

    fn object(&self) -> Result<&'a Map<String, Value>, PrimitiveFileError> {
        self.value
            .as_object()
            .ok_or_else(|| self.error("must be an object"))
    }

    fn get(&self, key: &str) -> Result<Node<'a>, PrimitiveFileError> {
        let path = format!("{}.{key}", self.path);
        let value = self
            .object()?
            .get(key)
            .ok_or_else(|| field_error(&path, "missing"))?;
        Ok(Node { value, path })
    }

    fn items(&self) -> Result<Vec<Node<'a>>, PrimitiveFileError> {
        let list = self
            .value
            .as_array()
            .ok_or_else(|| self.error("must be an array"))?;
        Ok(list
            .iter()
            .enumerate()
            .map(|(i, value)| Node {
                value,
                path: format!("{}[{i}]", self.path),
            })
            .collect())
    }

    fn text(&self) -> Result<&'a str, PrimitiveFileError> {
        self.value
            .as_str()
            .ok_or_else(|| self.error("must be a string"))
    }

    fn number(&self) -> Result<f64, PrimitiveFileError> {
        match self.value.as_f64() {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(self.error("must be a finite number")),
        }
    }

    fn non_negative(&self) -> Result<f64, PrimitiveFileError> {
        match self.number()? {
            v if v >= 0.0 => Ok(v),
            _ => Err(self.error("must be at least 0")),
        }
    }

    fn fraction(&self) -> Result<f64, PrimitiveFileError> {
        match self.number()? {
            v if (0.0..1.0).contains(&v) => Ok(v),
            _ => Err(self.error("must be in [0, 1)")),
        }
    }

    fn count(&self) -> Result<usize, PrimitiveFileError> {
        self.value
            .as_u64()
            .and_then(|v| usize::try_from(v).ok())
            .ok_or_else(|| self.error("must be a whole number, at least 0"))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::dmp::{learn, Demonstration};

    fn primitive() -> Primitive {
        let times_s: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let values = times_s.iter().flat_map(|&t| [t, 10.0 * t * t]).collect();
        let demo = Demonstration {
            channels: vec![Channel::joint("j"), Channel::position("m_x")],
            times_s,
            values,
        };
        let p = Parameters {
            basis_count: BasisCount::Fixed(5),
            ..Parameters::default()
        };
        learn(&[demo], &p).unwrap().primitive
    }

    #[test]
    fn a_primitive_file_reads_back_the_same() {
        let prim = primitive();
        let source = json!({"motion": "m"});
        let text = serde_json::to_vec(&prim.to_json(Some(&source))).unwrap();
        let (back, back_source) = read_primitive(&text).unwrap();
        assert_eq!(back, prim);
        assert_eq!(back_source, Some(source));
    }

    #[test]
    fn errors_name_the_json_path() {
        let mut file = primitive().to_json(None);
        file["channels"][1]["weights"][3] = json!("x");
        let e = read_primitive(&serde_json::to_vec(&file).unwrap()).unwrap_err();
        assert!(
            matches!(&e, PrimitiveFileError::Field { path, .. } if path == "$.channels[1].weights[3]"),
            "{e}"
        );
        let mut file = primitive().to_json(None);
        file["version"] = json!(2);
        let e = read_primitive(&serde_json::to_vec(&file).unwrap()).unwrap_err();
        assert!(matches!(&e, PrimitiveFileError::Field { path, .. } if path == "$.version"));
        let mut file = primitive().to_json(None);
        file["channels"][0]["spread"] = json!([1.0]);
        let e = read_primitive(&serde_json::to_vec(&file).unwrap()).unwrap_err();
        assert!(
            matches!(&e, PrimitiveFileError::Field { path, .. } if path == "$.channels[0].spread")
        );
        assert!(matches!(
            read_primitive(b"{"),
            Err(PrimitiveFileError::Syntax { .. })
        ));
        let mut file = primitive().to_json(None);
        file["overlap"] = json!(1.5);
        let e = read_primitive(&serde_json::to_vec(&file).unwrap()).unwrap_err();
        assert!(matches!(&e, PrimitiveFileError::Field { path, .. } if path == "$.overlap"));
    }
}

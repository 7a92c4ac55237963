//! The motion `.npz` that RL motion-tracking trainers load: the layout of BeyondMimic
//! (HybridRobotics `whole_body_tracking`, `scripts/csv_to_npz.py`) and mjlab (mujocolab `mjlab`,
//! `src/mjlab/scripts/csv_to_npz.py` writes it, `src/mjlab/tasks/tracking/mdp/commands.py`
//! `MotionLoader` reads it).
//!
//! | array | shape | dtype | holds |
//! |---|---|---|---|
//! | `fps` | `(1,)` | float64 | frames per second (both producers write `fps=[output_fps]`, and loaders read `data["fps"][0]`) |
//! | `joint_pos` | `(T, J)` | float32 | joint values (rad, m), the robot's joint order |
//! | `joint_vel` | `(T, J)` | float32 | their rates (rad/s, m/s) |
//! | `body_pos_w` | `(T, B, 3)` | float32 | body origins in the world frame (m) |
//! | `body_quat_w` | `(T, B, 4)` | float32 | body orientations, unit quaternions **w x y z** |
//! | `body_lin_vel_w` | `(T, B, 3)` | float32 | body origin velocities, world frame (m/s) |
//! | `body_ang_vel_w` | `(T, B, 3)` | float32 | body angular velocities, world frame (rad/s) |
//! | `joint_names` | `(J,)` | `<U` | the joints, in column order |
//! | `body_names` | `(B,)` | `<U` | the bodies, in body order |
//!
//! mjlab's loader indexes the body axis by the robot's body order (`find_bodies(body_names)`) and
//! takes body 0 as the floating base (its ghost sets the free joint's qpos from
//! `body_pos_w[:, 0]` and `body_quat_w[:, 0]`). The two name arrays are ours: the public producers
//! leave them out, so [`read`] accepts files without them (empty name lists).
//!
//! This module is the format only: arrays in, arrays out. Written like `np.savez` (a zip of `.npy`
//! members, stored uncompressed); read from `np.savez` and `np.savez_compressed` files. The `.npy`
//! members are written and read with the `npyz` crate, the zip with the `zip` crate.

use std::io::{Cursor, Read, Seek, Write};

use npyz::{DType, TypeStr, WriterBuilder};

use crate::error::{ParseError, Place};

/// The arrays of a motion `.npz`, frames first, flattened in C order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MotionNpz {
    /// Frames per second.
    pub fps: f64,
    /// Joint names, the column order of `joint_pos` (empty when the file names none).
    pub joint_names: Vec<String>,
    /// Body names, the body order of the `body_*` arrays (empty when the file names none).
    pub body_names: Vec<String>,
    /// Number of frames `T`.
    pub frames: usize,
    /// Number of joints `J`.
    pub joints: usize,
    /// Number of bodies `B`.
    pub bodies: usize,
    /// `T × J`: joint values, rad (m for slide joints).
    pub joint_pos: Vec<f32>,
    /// `T × J`: joint rates, rad/s (m/s).
    pub joint_vel: Vec<f32>,
    /// `T × B × 3`: body positions, world frame, m.
    pub body_pos_w: Vec<f32>,
    /// `T × B × 4`: body orientations, w x y z.
    pub body_quat_w: Vec<f32>,
    /// `T × B × 3`: body linear velocities, world frame, m/s.
    pub body_lin_vel_w: Vec<f32>,
    /// `T × B × 3`: body angular velocities, world frame, rad/s.
    pub body_ang_vel_w: Vec<f32>,
}

/// The largest member we read, in bytes (a 100 Hz, 1-hour motion of 60 bodies is ~300 MB).
pub const MAX_MEMBER_BYTES: u64 = 1 << 31;

impl MotionNpz {
    /// The shapes of the float arrays, in the order they are written: `(name, shape, values)`.
    fn float_arrays(&self) -> [(&'static str, Vec<u64>, &[f32]); 6] {
        let (t, j, b) = (self.frames as u64, self.joints as u64, self.bodies as u64);
        [
            ("joint_pos", vec![t, j], &self.joint_pos),
            ("joint_vel", vec![t, j], &self.joint_vel),
            ("body_pos_w", vec![t, b, 3], &self.body_pos_w),
            ("body_quat_w", vec![t, b, 4], &self.body_quat_w),
            ("body_lin_vel_w", vec![t, b, 3], &self.body_lin_vel_w),
            ("body_ang_vel_w", vec![t, b, 3], &self.body_ang_vel_w),
        ]
    }

    /// Checks that every array has the length its shape says and the names match the counts.
    pub fn check(&self) -> Result<(), ParseError> {
        for (name, shape, values) in self.float_arrays() {
            let expected: u64 = shape.iter().product();
            if values.len() as u64 != expected {
                return Err(ParseError::new(
                    Place::Member(name.into()),
                    format!("{} values for shape {shape:?}", values.len()),
                ));
            }
        }
        names_match("joint_names", &self.joint_names, self.joints)?;
        names_match("body_names", &self.body_names, self.bodies)
    }
}

fn names_match(member: &str, names: &[String], count: usize) -> Result<(), ParseError> {
    if names.is_empty() || names.len() == count {
        return Ok(());
    }
    Err(ParseError::new(
        Place::Member(member.into()),
        format!("{} names for {count} columns", names.len()),
    ))
}

/// Writes `npz` as `np.savez` does (members stored, not compressed). The zip needs to seek, so
/// the archive is built in memory and then written to `out`.
///
/// # Errors
/// When `npz` is inconsistent ([`MotionNpz::check`], as an `InvalidInput` I/O error) or `out`
/// fails.
pub fn write(npz: &MotionNpz, out: &mut dyn Write) -> std::io::Result<()> {
    npz.check()
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let stored = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(npz.body_pos_w.len() as u64 * 4 > u32::MAX as u64);
    member(&mut zip, "fps", stored)?;
    write_array::<f64>(&mut zip, plain("<f8"), &[1], [npz.fps].iter())?;
    for (name, shape, values) in npz.float_arrays() {
        member(&mut zip, name, stored)?;
        write_array::<f32>(&mut zip, plain("<f4"), &shape, values.iter())?;
    }
    for (name, names) in [
        ("joint_names", &npz.joint_names),
        ("body_names", &npz.body_names),
    ] {
        member(&mut zip, name, stored)?;
        write_strings(&mut zip, names)?;
    }
    let bytes = zip.finish().map_err(std::io::Error::other)?.into_inner();
    out.write_all(&bytes)
}

/// A dtype of a type string written here.
fn plain(type_str: &str) -> DType {
    DType::Plain(type_str.parse().expect("a valid numpy type string"))
}

fn member(
    zip: &mut zip::ZipWriter<Cursor<Vec<u8>>>,
    name: &str,
    options: zip::write::SimpleFileOptions,
) -> std::io::Result<()> {
    zip.start_file(npyz::npz::file_name_from_array_name(name), options)
        .map_err(std::io::Error::other)
}

fn write_array<'a, T: npyz::Serialize + 'a>(
    out: &mut dyn Write,
    dtype: DType,
    shape: &[u64],
    values: impl Iterator<Item = &'a T>,
) -> std::io::Result<()> {
    // npyz writes value by value: buffer them, so the zip sees large writes (1.7× faster).
    let mut buffered = std::io::BufWriter::with_capacity(1 << 16, out);
    let mut w = npyz::WriteOptions::<T>::new()
        .dtype(dtype)
        .shape(shape)
        .writer(&mut buffered)
        .begin_nd()?;
    for v in values {
        w.push(v)?;
    }
    w.finish()?;
    buffered.flush()
}

/// A 1-D array of Unicode strings, `<U{longest}` as `np.asarray(list_of_str)` makes it.
fn write_strings(out: &mut dyn Write, names: &[String]) -> std::io::Result<()> {
    let longest = names.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    let type_str: TypeStr = format!("<U{}", longest.max(1))
        .parse()
        .map_err(std::io::Error::other)?;
    let mut w = npyz::WriteOptions::<str>::new()
        .dtype(DType::Plain(type_str))
        .shape(&[names.len() as u64])
        .writer(out)
        .begin_nd()?;
    for n in names {
        w.push(n.as_str())?;
    }
    w.finish()
}

/// Reads a motion `.npz` (from `np.savez` or `np.savez_compressed`): float32 or float64 arrays,
/// `fps` as a scalar or a one-element array of any number type, the name arrays optional.
///
/// # Errors
/// A [`ParseError`] naming the member (`Place::Member`) or `Place::File` for a broken zip: missing
/// arrays, shapes that disagree, other dtypes, Fortran order, members over [`MAX_MEMBER_BYTES`].
pub fn read<R: Read + Seek>(input: R) -> Result<MotionNpz, ParseError> {
    let mut zip = zip::ZipArchive::new(input)
        .map_err(|e| ParseError::new(Place::File, format!("not an npz (zip) archive: {e}")))?;
    let fps = read_fps(&mut zip)?;
    let joint_pos = read_floats(&mut zip, "joint_pos", 2)?;
    let (frames, joints) = (joint_pos.shape[0], joint_pos.shape[1]);
    let body_pos = read_floats(&mut zip, "body_pos_w", 3)?;
    let bodies = body_pos.shape[1];
    let mut npz = MotionNpz {
        fps,
        frames,
        joints,
        bodies,
        joint_pos: joint_pos.values,
        body_pos_w: body_pos.values,
        ..MotionNpz::default()
    };
    let expect = |name: &'static str, shape: &[usize]| (name, shape.to_vec());
    for (name, shape) in [
        expect("joint_vel", &[frames, joints]),
        expect("body_quat_w", &[frames, bodies, 4]),
        expect("body_lin_vel_w", &[frames, bodies, 3]),
        expect("body_ang_vel_w", &[frames, bodies, 3]),
    ] {
        let array = read_floats(&mut zip, name, shape.len())?;
        if array.shape != shape {
            return Err(ParseError::new(
                Place::Member(name.into()),
                format!(
                    "shape {:?}, but joint_pos and body_pos_w make it {shape:?}",
                    array.shape
                ),
            ));
        }
        let slot = match name {
            "joint_vel" => &mut npz.joint_vel,
            "body_quat_w" => &mut npz.body_quat_w,
            "body_lin_vel_w" => &mut npz.body_lin_vel_w,
            _ => &mut npz.body_ang_vel_w,
        };
        *slot = array.values;
    }
    if body_pos.shape[0] != frames || body_pos.shape[2] != 3 {
        return Err(ParseError::new(
            Place::Member("body_pos_w".into()),
            format!(
                "shape {:?}, but joint_pos has {frames} frames: expected ({frames}, B, 3)",
                body_pos.shape
            ),
        ));
    }
    npz.joint_names = read_names(&mut zip, "joint_names")?;
    npz.body_names = read_names(&mut zip, "body_names")?;
    npz.check()?;
    Ok(npz)
}

/// A float array as read: its shape and its values as f32.
struct Floats {
    shape: Vec<usize>,
    values: Vec<f32>,
}

type Archive<R> = zip::ZipArchive<R>;

/// The `.npy` member `name`, checked for size and order; `None` when absent.
fn open_member<'z, R: Read + Seek>(
    zip: &'z mut Archive<R>,
    name: &str,
) -> Result<Option<npyz::NpyFile<zip::read::ZipFile<'z, R>>>, ParseError> {
    let at = || Place::Member(name.into());
    let file = match zip.by_name(&npyz::npz::file_name_from_array_name(name)) {
        Ok(file) => file,
        Err(zip::result::ZipError::FileNotFound) => return Ok(None),
        Err(e) => return Err(ParseError::new(at(), e.to_string())),
    };
    if file.size() > MAX_MEMBER_BYTES {
        return Err(ParseError::new(
            at(),
            format!("{} bytes, more than {MAX_MEMBER_BYTES}", file.size()),
        ));
    }
    let declared = file.size();
    let npy = npyz::NpyFile::new(file).map_err(|e| ParseError::new(at(), e.to_string()))?;
    if npy.order() == npyz::Order::Fortran && npy.shape().len() > 1 {
        return Err(ParseError::new(at(), "Fortran order is not supported"));
    }
    // Guards the allocation: the shape must fit in the member's bytes.
    let item = match npy.dtype() {
        DType::Plain(t) => t.num_bytes().unwrap_or(0) as u64,
        _ => 0,
    };
    let count = npy
        .shape()
        .iter()
        .try_fold(1u64, |n, &d| n.checked_mul(d))
        .unwrap_or(u64::MAX);
    if count.saturating_mul(item.max(1)) > declared {
        return Err(ParseError::new(
            at(),
            format!("shape {:?} does not fit in {declared} bytes", npy.shape()),
        ));
    }
    Ok(Some(npy))
}

fn required<'z, R: Read + Seek>(
    zip: &'z mut Archive<R>,
    name: &str,
) -> Result<npyz::NpyFile<zip::read::ZipFile<'z, R>>, ParseError> {
    open_member(zip, name)?
        .ok_or_else(|| ParseError::new(Place::Member(name.into()), "array missing"))
}

fn read_floats<R: Read + Seek>(
    zip: &mut Archive<R>,
    name: &str,
    dims: usize,
) -> Result<Floats, ParseError> {
    let at = || Place::Member(name.into());
    let npy = required(zip, name)?;
    let shape: Vec<usize> = npy.shape().iter().map(|&d| d as usize).collect();
    if shape.len() != dims {
        return Err(ParseError::new(
            at(),
            format!("{} dimensions, expected {dims}", shape.len()),
        ));
    }
    let values = match float_size(&npy.dtype()) {
        Some(4) => npy.into_vec::<f32>(),
        Some(8) => npy
            .into_vec::<f64>()
            .map(|v| v.into_iter().map(|x| x as f32).collect()),
        _ => {
            return Err(ParseError::new(
                at(),
                format!("dtype {}, expected float32 or float64", npy.dtype().descr()),
            ))
        }
    }
    .map_err(|e| ParseError::new(at(), e.to_string()))?;
    Ok(Floats { shape, values })
}

fn float_size(dtype: &DType) -> Option<usize> {
    match dtype {
        DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => t.num_bytes(),
        _ => None,
    }
}

/// `fps`: a scalar or one-element array, float or integer.
fn read_fps<R: Read + Seek>(zip: &mut Archive<R>) -> Result<f64, ParseError> {
    let at = || Place::Member("fps".into());
    let npy = required(zip, "fps")?;
    if npy.shape().iter().product::<u64>() != 1 {
        return Err(ParseError::new(
            at(),
            format!("shape {:?}, expected one value", npy.shape()),
        ));
    }
    let dtype = npy.dtype();
    let DType::Plain(t) = &dtype else {
        return Err(ParseError::new(at(), "not a number"));
    };
    let value = match (t.type_char(), t.size_field()) {
        (npyz::TypeChar::Float, 4) => npy.into_vec::<f32>().map(|v| v[0] as f64),
        (npyz::TypeChar::Float, 8) => npy.into_vec::<f64>().map(|v| v[0]),
        (npyz::TypeChar::Int, 8) => npy.into_vec::<i64>().map(|v| v[0] as f64),
        (npyz::TypeChar::Int, 4) => npy.into_vec::<i32>().map(|v| v[0] as f64),
        _ => return Err(ParseError::new(at(), format!("dtype {}", dtype.descr()))),
    }
    .map_err(|e| ParseError::new(at(), e.to_string()))?;
    if !(value.is_finite() && value > 0.0) {
        return Err(ParseError::new(at(), format!("{value} is no frame rate")));
    }
    Ok(value)
}

/// A 1-D string array (`<U` or `|S`); empty when absent.
fn read_names<R: Read + Seek>(zip: &mut Archive<R>, name: &str) -> Result<Vec<String>, ParseError> {
    let at = || Place::Member(name.into());
    let Some(npy) = open_member(zip, name)? else {
        return Ok(Vec::new());
    };
    if npy.shape().len() != 1 {
        return Err(ParseError::new(at(), "names must be a 1-D array"));
    }
    npy.into_vec::<String>()
        .map_err(|e| ParseError::new(at(), format!("not a string array: {e}")))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    pub(crate) fn two_frames() -> MotionNpz {
        MotionNpz {
            fps: 50.0,
            joint_names: vec!["knee".into(), "hip_ü".into()],
            body_names: vec!["pelvis".into()],
            frames: 2,
            joints: 2,
            bodies: 1,
            joint_pos: vec![0.1, 0.2, 0.3, 0.4],
            joint_vel: vec![1.0, 2.0, 3.0, 4.0],
            body_pos_w: vec![0.0, 0.0, 0.8, 0.1, 0.0, 0.8],
            body_quat_w: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            body_lin_vel_w: vec![5.0, 0.0, 0.0, 5.0, 0.0, 0.0],
            body_ang_vel_w: vec![0.0; 6],
        }
    }

    #[test]
    fn what_is_written_reads_back() {
        let npz = two_frames();
        let mut bytes = Vec::new();
        write(&npz, &mut bytes).unwrap();
        assert_eq!(read(Cursor::new(&bytes)).unwrap(), npz);
    }

    #[test]
    fn the_members_are_those_numpy_names() {
        let mut bytes = Vec::new();
        write(&two_frames(), &mut bytes).unwrap();
        let zip = zip::ZipArchive::new(Cursor::new(&bytes)).unwrap();
        let mut names: Vec<&str> = zip.file_names().collect();
        names.sort();
        assert_eq!(
            names,
            [
                "body_ang_vel_w.npy",
                "body_lin_vel_w.npy",
                "body_names.npy",
                "body_pos_w.npy",
                "body_quat_w.npy",
                "fps.npy",
                "joint_names.npy",
                "joint_pos.npy",
                "joint_vel.npy"
            ]
        );
    }

    #[test]
    fn inconsistent_arrays_are_refused_on_writing_and_reading() {
        let mut npz = two_frames();
        npz.joint_vel.pop();
        assert!(write(&npz, &mut Vec::new()).is_err());
        let mut npz = two_frames();
        npz.body_names.push("extra".into());
        let e = npz.check().unwrap_err();
        assert_eq!(e.at, Place::Member("body_names".into()));
    }

    #[test]
    fn a_missing_array_is_named() {
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        zip.start_file("fps.npy", zip::write::SimpleFileOptions::default())
            .unwrap();
        write_array::<f64>(&mut zip, plain("<f8"), &[1], [30.0].iter()).unwrap();
        let bytes = zip.finish().unwrap().into_inner();
        let e = read(Cursor::new(bytes)).unwrap_err();
        assert_eq!(e.at, Place::Member("joint_pos".into()));
        let e = read(Cursor::new(b"PK not really".to_vec())).unwrap_err();
        assert_eq!(e.at, Place::File);
    }
}

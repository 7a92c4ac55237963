//! Which way is up in a capture file, and the rotation that brings its coordinates into the MMM
//! world frame (z up; the reference model faces +y with +x to its right in the zero pose).
//!
//! Capture formats disagree: OpenSim TRC and OptiTrack Motive are y up, Vicon and Qualisys z up,
//! C3D has no standard at all. [`Up`] names a file's vertical axis with its sign; [`Up::to_mmm`]
//! is the proper rotation (a signed permutation, so exact in floating point) that turns it into
//! +z. For y up it is the BVH convention (facing +z, +x to the left): MMM `(x, y, z) = (−X, Z, Y)`,
//! so a walk along OpenSim's +X comes out along MMM's −x, and our own TRC/BVH exports read back
//! bit-exact. [`detect`] finds the vertical of a human capture from its markers.

use nalgebra::{Matrix3, Vector3};

use crate::marker::MarkerMotion;

/// A file's vertical axis: which coordinate grows upwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Up {
    /// 0, 1, 2 for x, y, z.
    pub axis: u8,
    /// The coordinate grows downwards (`-y`).
    pub negative: bool,
}

impl Up {
    /// +x up.
    pub const X: Up = Up::new(0, false);
    /// +y up (OpenSim TRC, OptiTrack Motive, BVH).
    pub const Y: Up = Up::new(1, false);
    /// +z up (MMM, Vicon, Qualisys).
    pub const Z: Up = Up::new(2, false);

    const fn new(axis: u8, negative: bool) -> Up {
        Up { axis, negative }
    }

    /// Parse `x`, `y`, `z`, optionally signed (`-y`, `+z`), in either case.
    ///
    /// ```
    /// use mmm_converters::axes::Up;
    /// assert_eq!(Up::parse("y"), Some(Up::Y));
    /// assert_eq!(Up::parse("-Z").map(|u| u.to_string()), Some("-z".to_string()));
    /// assert_eq!(Up::parse("w"), None);
    /// ```
    pub fn parse(s: &str) -> Option<Up> {
        let s = s.trim();
        let (negative, name) = match s.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, s.strip_prefix('+').unwrap_or(s)),
        };
        let axis = match name.to_ascii_lowercase().as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return None,
        };
        Some(Up::new(axis, negative))
    }

    /// The rotation from file coordinates to the MMM world: `mmm = to_mmm() · file`. A signed
    /// permutation with determinant +1 that takes the up axis to +z.
    pub fn to_mmm(self) -> Matrix3<f64> {
        let m = match self.axis {
            // x up: MMM (x, y, z) = (Y, Z, X).
            0 => Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0),
            // y up, facing +Z: MMM (x, y, z) = (−X, Z, Y).
            1 => Matrix3::new(-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0),
            _ => Matrix3::identity(),
        };
        if self.negative {
            // Turn half a revolution about MMM's x: the file's downward axis becomes +z.
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)) * m
        } else {
            m
        }
    }

    /// The rotation from the MMM world to file coordinates (the inverse of [`Up::to_mmm`]).
    pub fn from_mmm(self) -> Matrix3<f64> {
        self.to_mmm().transpose()
    }

    /// Whether the file's axes are MMM's own (z up).
    pub fn is_mmm(self) -> bool {
        self == Up::Z
    }
}

impl std::fmt::Display for Up {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = ["x", "y", "z"][usize::from(self.axis.min(2))];
        let sign = if self.negative { "-" } else { "" };
        write!(f, "{sign}{name}")
    }
}

impl std::str::FromStr for Up {
    type Err = String;
    fn from_str(s: &str) -> Result<Up, String> {
        Up::parse(s)
            .ok_or_else(|| format!("{s:?} is no axis: expected x, y or z, optionally signed (-y)"))
    }
}

/// How the up axis of a capture was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpSource {
    /// Given by the user (`--up`).
    Given,
    /// The format's convention (OpenSim TRC: y; Vicon, Qualisys: z).
    Format,
    /// Found in the markers ([`detect`]).
    Detected,
    /// The data shows no clear vertical and the format has no convention: z assumed.
    Assumed,
}

impl UpSource {
    /// The word used in notes and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            UpSource::Given => "given",
            UpSource::Format => "format",
            UpSource::Detected => "detected",
            UpSource::Assumed => "assumed",
        }
    }
}

/// A file's up axis and how it was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UpChoice {
    /// The up axis, in the file's coordinates.
    pub up: Up,
    /// Given, the format's convention, detected or assumed.
    pub source: UpSource,
}

/// Fewer present markers than this in a frame tell nothing about the body's extent.
const MIN_MARKERS: usize = 4;
/// Frames looked at, spread evenly over the capture.
const SAMPLE_FRAMES: usize = 200;
/// The vertical extent of a standing or walking body is 2.5–4× its width; a T-pose's arm span
/// equals the height. Below this ratio the extents do not tell the vertical.
const MIN_EXTENT_RATIO: f64 = 1.4;

/// The vertical of a human capture, from its markers: the axis along which the body is longest in
/// most frames (a person is taller than wide or deep, even walking), oriented so that head
/// markers lie above foot markers (or, without such labels, so that the markers lie above the lab
/// floor at 0). `None` when the data does not tell: too few markers, a T-pose, no sign.
pub fn detect(m: &MarkerMotion) -> Option<Up> {
    let points: Vec<usize> = (0..m.points())
        .filter(|&p| m.kinds.get(p).copied().unwrap_or_default().is_marker())
        .collect();
    if points.len() < MIN_MARKERS || m.frames == 0 {
        return None;
    }
    let axis = longest_axis(m, &points)?;
    let negative = downward(m, &points, axis)?;
    Some(Up::new(axis as u8, negative))
}

/// The axis along which the median per-frame extent is clearly the largest.
fn longest_axis(m: &MarkerMotion, points: &[usize]) -> Option<usize> {
    let median = median_extents(m, points)?;
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| median[b].total_cmp(&median[a]));
    (median[order[0]] > MIN_EXTENT_RATIO * median[order[1]]).then_some(order[0])
}

/// The body's size in file units: the median over sampled frames of the markers' largest extent
/// along an axis (a standing adult: about 1700 in mm, 1.7 in m). `None` with too few markers.
pub fn body_extent(m: &MarkerMotion) -> Option<f64> {
    let points: Vec<usize> = (0..m.points())
        .filter(|&p| m.kinds.get(p).copied().unwrap_or_default().is_marker())
        .collect();
    let median = median_extents(m, &points)?;
    Some(median.into_iter().fold(0.0, f64::max))
}

/// Per axis, the median over sampled frames of the markers' extent (frames with at least
/// `MIN_MARKERS` finite markers).
fn median_extents(m: &MarkerMotion, points: &[usize]) -> Option<[f64; 3]> {
    if points.len() < MIN_MARKERS || m.frames == 0 {
        return None;
    }
    let step = (m.frames / SAMPLE_FRAMES).max(1);
    let mut extents: [Vec<f64>; 3] = Default::default();
    for f in (0..m.frames).step_by(step) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut n = 0;
        for &p in points {
            if let Some(v) = m.position(f, p).filter(|v| v.iter().all(|c| c.is_finite())) {
                n += 1;
                for a in 0..3 {
                    lo[a] = lo[a].min(v[a]);
                    hi[a] = hi[a].max(v[a]);
                }
            }
        }
        if n >= MIN_MARKERS {
            for a in 0..3 {
                extents[a].push(hi[a] - lo[a]);
            }
        }
    }
    let mut median = [0.0; 3];
    for a in 0..3 {
        median[a] = mmm_median(&mut extents[a])?;
    }
    Some(median)
}

fn mmm_median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Labels of markers on the head and upper trunk, and on the feet (upper case, prefix stripped).
fn is_head(label: &str) -> bool {
    [
        "HEAD", "FHD", "BHD", "HED", "C7", "CLAV", "STRN", "SHO", "TOP", "FOREHEAD", "TEMPLE",
    ]
    .iter()
    .any(|k| label.contains(k))
}

fn is_foot(label: &str) -> bool {
    [
        "TOE", "HEE", "HEEL", "ANK", "MT1", "MT5", "MTH", "FOOT", "CAL",
    ]
    .iter()
    .any(|k| label.contains(k))
}

/// Whether the axis points down: head markers below foot markers, or, without such labels, the
/// markers' mean clearly below the lab floor at 0. `None` when neither tells.
fn downward(m: &MarkerMotion, points: &[usize], axis: usize) -> Option<bool> {
    let mut head = Mean::default();
    let mut foot = Mean::default();
    let mut all = Mean::default();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let step = (m.frames / SAMPLE_FRAMES).max(1);
    for &p in points {
        let label = MarkerMotion::strip_prefix(&m.labels[p]).to_ascii_uppercase();
        let (head_label, foot_label) = (is_head(&label), is_foot(&label));
        for f in (0..m.frames).step_by(step) {
            let Some(v) = m.position(f, p).map(|v| v[axis]).filter(|v| v.is_finite()) else {
                continue;
            };
            all.add(v);
            lo = lo.min(v);
            hi = hi.max(v);
            if head_label {
                head.add(v);
            } else if foot_label {
                foot.add(v);
            }
        }
    }
    if let (Some(h), Some(f)) = (head.get(), foot.get()) {
        return Some(h < f);
    }
    let mean = all.get()?;
    let extent = hi - lo;
    (mean.abs() > 0.2 * extent).then_some(mean < 0.0)
}

#[derive(Default)]
struct Mean {
    sum: f64,
    n: usize,
}

impl Mean {
    fn add(&mut self, v: f64) {
        self.sum += v;
        self.n += 1;
    }
    fn get(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
}

/// Rotate every sample of `m` from the file's axes into the MMM world (exact: a signed
/// permutation). Nothing to do for z up.
pub fn orient(m: &mut MarkerMotion, up: Up) {
    if !up.is_mmm() {
        rotate(m, &up.to_mmm());
    }
}

/// Rotate every sample of `m` from the MMM world into a file's axes (the inverse of [`orient`]).
pub fn to_file_axes(m: &mut MarkerMotion, up: Up) {
    if !up.is_mmm() {
        rotate(m, &up.from_mmm());
    }
}

fn rotate(m: &mut MarkerMotion, r: &Matrix3<f64>) {
    let turn = |v: [f64; 3]| -> [f64; 3] {
        let w = r * Vector3::from(v);
        [w.x, w.y, w.z]
    };
    match &mut m.positions {
        crate::marker::Positions::F64(v) => v.iter_mut().for_each(|s| *s = turn(*s)),
        // A signed permutation of f32 values is exact in f32.
        crate::marker::Positions::F32(v) => v
            .iter_mut()
            .for_each(|s| *s = turn(s.map(f64::from)).map(|c| c as f32)),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::marker::{PointKind, Positions};

    #[test]
    fn every_up_axis_is_a_proper_rotation_to_z() {
        for s in ["x", "y", "z", "-x", "-y", "-z"] {
            let up = Up::parse(s).unwrap();
            let r = up.to_mmm();
            assert!((r.determinant() - 1.0).abs() < 1e-12, "{s}");
            let mut file_up = Vector3::zeros();
            file_up[usize::from(up.axis)] = if up.negative { -1.0 } else { 1.0 };
            assert_eq!(r * file_up, Vector3::z(), "{s}");
            assert_eq!(up.from_mmm() * r, Matrix3::identity(), "{s}");
            assert_eq!(up.to_string(), s);
        }
    }

    #[test]
    fn y_up_is_the_bvh_convention() {
        assert_eq!(Up::Y.to_mmm(), crate::bvh::UpAxis::Y.bvh_to_mmm());
    }

    /// A standing person 1.7 m tall in y-up lab coordinates, feet at y = 0.
    fn standing_y_up(frames: usize) -> MarkerMotion {
        let body = [
            ("LFHD", [-80.0, 1700.0, 50.0]),
            ("RFHD", [80.0, 1700.0, 50.0]),
            ("C7", [0.0, 1450.0, -80.0]),
            ("LASI", [-120.0, 950.0, 60.0]),
            ("RASI", [120.0, 950.0, 60.0]),
            ("LHEE", [-100.0, 60.0, -60.0]),
            ("RTOE", [100.0, 40.0, 150.0]),
        ];
        let mut positions = Vec::new();
        for f in 0..frames {
            for (_, p) in &body {
                positions.push([p[0], p[1], p[2] + 10.0 * f as f64]);
            }
        }
        MarkerMotion {
            labels: body.iter().map(|(l, _)| l.to_string()).collect(),
            kinds: vec![PointKind::Marker; body.len()],
            frames,
            present: vec![true; positions.len()],
            positions: Positions::F64(positions),
            ..MarkerMotion::default()
        }
    }

    #[test]
    fn detects_the_vertical_and_its_sign() {
        let m = standing_y_up(20);
        assert_eq!(detect(&m), Some(Up::Y));
        let mut down = m.clone();
        if let Positions::F64(v) = &mut down.positions {
            v.iter_mut().for_each(|s| s[1] = -s[1]);
        }
        assert_eq!(detect(&down), Some(Up::parse("-y").unwrap()));
        let mut oriented = m;
        orient(&mut oriented, Up::Y);
        assert_eq!(detect(&oriented), Some(Up::Z));
        assert!(oriented.position(0, 0).unwrap()[2] > 1600.0);
    }

    #[test]
    fn too_few_markers_tell_nothing() {
        let mut m = standing_y_up(3);
        m.kinds[0..5].fill(PointKind::Angle);
        assert_eq!(detect(&m), None);
    }

    #[test]
    fn orient_and_back_is_exact() {
        let m = standing_y_up(5);
        for s in ["x", "y", "-x", "-y", "-z"] {
            let up = Up::parse(s).unwrap();
            let mut t = m.clone();
            orient(&mut t, up);
            to_file_axes(&mut t, up);
            assert_eq!(t, m, "{s}");
        }
    }
}

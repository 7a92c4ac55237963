//! The motion viewer page (`mmm view`): tracks of named 3-D points over time (the model's
//! skeleton after forward kinematics, recorded markers, robot links), embedded as JSON into one
//! self-contained HTML page (`viewer.html`, hand-written canvas code, no network).
//!
//! A robot is just another [`Track`] with parents: [`crate::robot::page_track`] makes one from a
//! robot's link trajectories.

mod of;

use std::io::{self, Write};

use mmm::kinematics::motion::{Missing, MotionFk};
use mmm::kinematics::KinematicTree;
use mmm::{MarkerSensor, Motion};
#[cfg(test)]
use serde_json::{json, Value};

pub use of::{capture, motions, Made};

const TEMPLATE: &str = include_str!("viewer.html");
const DATA_SLOT: &str = "/*MMM_VIEW_DATA*/null";
const TITLE_SLOT: &str = "<title>mmm view</title>";

/// At most this many frames of a track go on a page; longer tracks keep every k-th frame (with
/// their times, so playback keeps its speed). A browser plays 20,000 frames of a 125-node
/// skeleton smoothly; a 30-minute capture at 100 Hz (176,851 frames) made a 1 GB page.
pub const MAX_PAGE_FRAMES: usize = 20_000;
/// At most this many points (frames × points) of a track go on a page: ~50 MB of JSON per track
/// (a point is ~24 bytes of text), whatever the number of points.
pub const MAX_PAGE_POINTS: usize = 2_000_000;

/// The stride that keeps a track of `frames` × `points` within [`MAX_PAGE_FRAMES`] and
/// [`MAX_PAGE_POINTS`]: 1 (every frame) for all but very long motions.
pub fn page_stride(frames: usize, points: usize) -> usize {
    let by_frames = frames.div_ceil(MAX_PAGE_FRAMES);
    let by_points = frames
        .saturating_mul(points.max(1))
        .div_ceil(MAX_PAGE_POINTS);
    by_frames.max(by_points).max(1)
}

/// The note a page of a decimated track gets (`None` when every frame is shown).
pub fn decimation_note(track: &Track, frames: usize) -> Option<String> {
    let shown = track.times_s.len();
    (shown < frames).then(|| {
        format!(
            "'{}': {frames} frames are too many for one page; every {}th frame is shown ({shown} frames, same duration)",
            track.name,
            page_stride(frames, track.points.len())
        )
    })
}

/// Named points over time, world frame, mm (MMM's z-up frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    /// What the page calls the track: the motion's or subject's name.
    pub name: String,
    /// Point names: nodes, markers or links.
    pub points: Vec<String>,
    /// Parent point of each point, for the lines drawn between them; `None` for none.
    pub parents: Vec<Option<usize>>,
    /// Time of each frame, s.
    pub times_s: Vec<f64>,
    /// frames × points; `None` where the point is missing in that frame.
    pub positions_mm: Vec<Option<[f64; 3]>>,
}

/// What a page shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// The page's title (the input's file name).
    pub title: String,
    /// Skeletons: the nodes of a model after forward kinematics, lines to parents.
    pub skeletons: Vec<Track>,
    /// Recorded markers, without lines.
    pub markers: Vec<Track>,
    /// Robot links, lines to parent links ([`crate::robot::page_track`]).
    pub robots: Vec<Track>,
}

/// The skeleton of a motion: every node of `tree` after forward kinematics, lines to parents.
/// Only the frames a page shows are kept ([`page_stride`]); also returns the motion's frame count.
pub fn skeleton_track(motion: &Motion, tree: &KinematicTree) -> (Track, usize) {
    let t = motion.joint_trajectory();
    let nodes = tree.nodes();
    let stride = page_stride(t.frames(), nodes.len());
    let kept = t.frames().div_ceil(stride);
    let mut positions_mm = Vec::with_capacity(kept * nodes.len());
    MotionFk::new(tree, &t, Missing::Origin).for_each(|frame| match frame.fk {
        _ if frame.index % stride != 0 => {}
        Some(ws) => positions_mm.extend((0..nodes.len()).map(|n| {
            let p = ws.node_origin_mm(n);
            Some([p.x, p.y, p.z])
        })),
        None => positions_mm.extend(std::iter::repeat_n(None, nodes.len())),
    });
    let track = Track {
        name: motion.name.clone(),
        points: nodes.iter().map(|n| n.name.clone()).collect(),
        parents: nodes.iter().map(|n| n.parent).collect(),
        times_s: t.timesteps_s.iter().step_by(stride).copied().collect(),
        positions_mm,
    };
    (track, t.frames())
}

/// Recorded markers as a track without lines; only the frames a page shows ([`page_stride`]).
pub fn marker_track(name: &str, sensor: &MarkerSensor) -> Track {
    let n = sensor.labels.len();
    let stride = page_stride(sensor.frames(), n);
    let positions_mm = (0..sensor.frames())
        .step_by(stride)
        .flat_map(|f| (0..n).map(move |l| sensor.position_mm(f, l)))
        .map(|p| p.filter(|p| p.iter().all(|v| v.is_finite())))
        .collect();
    Track {
        name: name.to_string(),
        points: sensor.labels.clone(),
        parents: vec![None; n],
        times_s: sensor.timesteps_s.iter().step_by(stride).copied().collect(),
        positions_mm,
    }
}

/// The markers of one subject of a capture (`points`, labels without `Subject:` prefix) as a
/// track: the [`marker_track`] of the sensor `MarkerMotion::subject_sensor` would make, read
/// from the capture directly (only the frames a page shows, no full copy).
pub fn capture_marker_track(
    name: &str,
    markers: &mmm_converters::MarkerMotion,
    points: &[usize],
) -> Track {
    let stride = page_stride(markers.frames, points.len());
    let frames = (0..markers.frames).step_by(stride);
    let positions_mm = frames
        .clone()
        .flat_map(|f| points.iter().map(move |&p| markers.position_mm(f, p)))
        .map(|p| p.filter(|p| p.iter().all(|v| v.is_finite())))
        .collect();
    Track {
        name: name.to_string(),
        points: points
            .iter()
            .map(|&p| mmm_converters::MarkerMotion::strip_prefix(&markers.labels[p]).to_string())
            .collect(),
        parents: vec![None; points.len()],
        times_s: frames.map(|f| markers.time_s(f)).collect(),
        positions_mm,
    }
}

impl Track {
    /// The frames a page shows ([`page_stride`]): the track itself when within the caps.
    pub fn for_page(mut self) -> Track {
        let frames = self.times_s.len();
        let n = self.points.len();
        let stride = page_stride(frames, n);
        if stride > 1 && self.positions_mm.len() == frames * n {
            self.times_s = self.times_s.iter().step_by(stride).copied().collect();
            self.positions_mm = self
                .positions_mm
                .chunks(n.max(1))
                .step_by(stride)
                .flatten()
                .copied()
                .collect();
        }
        self
    }

    /// `{"name", "points", "parents", "times", "frames": [[x, y, z, …] per frame]}`; positions
    /// rounded to 0.1 mm, a missing point as nulls. (The reference of [`Track::write_json`].)
    #[cfg(test)]
    fn to_json(&self) -> Value {
        let n = self.points.len().max(1);
        let round = |v: f64| (v * 10.0).round() / 10.0;
        let frames: Vec<Value> = self
            .positions_mm
            .chunks(n)
            .map(|frame| {
                let flat: Vec<Value> = frame
                    .iter()
                    .flat_map(|p| match p {
                        Some(p) => p.map(|v| json!(round(v))),
                        None => [Value::Null, Value::Null, Value::Null],
                    })
                    .collect();
                Value::Array(flat)
            })
            .collect();
        let parents: Vec<Value> = self
            .parents
            .iter()
            .map(|p| p.map_or(json!(-1), |p| json!(p)))
            .collect();
        let times: Vec<f64> = self
            .times_s
            .iter()
            .map(|t| (t * 1e6).round() / 1e6)
            .collect();
        json!({
            "name": self.name,
            "points": self.points,
            "parents": parents,
            "times": times,
            "frames": frames,
        })
    }
}

impl Scene {
    /// The page's data as a JSON tree (the reference of [`Scene::write_html`]).
    #[cfg(test)]
    pub fn to_json(&self) -> Value {
        let tracks = |t: &[Track]| Value::Array(t.iter().map(Track::to_json).collect());
        json!({
            "title": self.title,
            "skeletons": tracks(&self.skeletons),
            "markers": tracks(&self.markers),
            "robots": tracks(&self.robots),
        })
    }

    /// The page: the template with the scene's JSON in place. `</` is escaped so that no name can
    /// end the script element. (The page in memory; [`Scene::write_html`] streams it.)
    #[cfg(test)]
    pub fn to_html(&self) -> String {
        let mut page = Vec::new();
        self.write_html(&mut page)
            .expect("writing to memory cannot fail");
        String::from_utf8(page).expect("the page is UTF-8")
    }

    /// Write the page to `w` as it is made, frame by frame: the same bytes as `Scene::to_html`
    /// (the compact JSON of `Scene::to_json`, `</` escaped; both test-only), without the JSON tree
    /// or the page in memory (they took ~25× the data: 4.3 GB for a 150 MB capture).
    pub fn write_html(&self, w: &mut dyn Write) -> io::Result<()> {
        let (before, after) = TEMPLATE
            .split_once(DATA_SLOT)
            .expect("the template has a data slot");
        // The title slot is before the data (the data cannot contain `</title>`: `</` is escaped).
        w.write_all(
            before
                .replacen(TITLE_SLOT, &title_element(&self.title), 1)
                .as_bytes(),
        )?;
        // Keys in the order of `to_json` (serde_json keeps insertion order in this build).
        let mut out = Vec::with_capacity(1 << 16);
        out.extend_from_slice(b"{\"title\":");
        json_string(&mut out, &self.title);
        for (key, tracks) in [
            ("skeletons", &self.skeletons),
            ("markers", &self.markers),
            ("robots", &self.robots),
        ] {
            out.extend_from_slice(format!(",\"{key}\":[").as_bytes());
            for (k, track) in tracks.iter().enumerate() {
                if k > 0 {
                    out.push(b',');
                }
                track.write_json(&mut out, w)?;
            }
            out.push(b']');
        }
        out.push(b'}');
        w.write_all(&out)?;
        w.write_all(after.as_bytes())
    }
}

/// `s` as a JSON string, `</` written `<\/` (only strings can hold a `<`).
fn json_string(out: &mut Vec<u8>, s: &str) {
    let start = out.len();
    serde_json::to_writer(&mut *out, s).expect("writing to memory cannot fail");
    if out[start..].windows(2).any(|p| p == b"</") {
        let escaped = String::from_utf8_lossy(&out[start..]).replace("</", "<\\/");
        out.truncate(start);
        out.extend_from_slice(escaped.as_bytes());
    }
}

/// A number as serde_json writes an `f64` (shortest round trip; `null` when not finite).
fn json_f64(out: &mut Vec<u8>, v: f64) {
    serde_json::to_writer(&mut *out, &v).expect("writing to memory cannot fail");
}

impl Track {
    /// `Track::to_json` as compact text into `out`, passed on to `w` every 64 KiB.
    fn write_json(&self, out: &mut Vec<u8>, w: &mut dyn Write) -> io::Result<()> {
        out.extend_from_slice(b"{\"name\":");
        json_string(out, &self.name);
        out.extend_from_slice(b",\"points\":[");
        for (k, p) in self.points.iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            json_string(out, p);
        }
        out.extend_from_slice(b"],\"parents\":[");
        for (k, p) in self.parents.iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            match p {
                Some(p) => out.extend_from_slice(p.to_string().as_bytes()),
                None => out.extend_from_slice(b"-1"),
            }
        }
        out.extend_from_slice(b"],\"times\":[");
        for (k, t) in self.times_s.iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            json_f64(out, (t * 1e6).round() / 1e6);
            if out.len() > 1 << 16 {
                w.write_all(out)?;
                out.clear();
            }
        }
        out.extend_from_slice(b"],\"frames\":[");
        let n = self.points.len().max(1);
        for (f, frame) in self.positions_mm.chunks(n).enumerate() {
            if f > 0 {
                out.push(b',');
            }
            out.push(b'[');
            for (k, p) in frame.iter().enumerate() {
                if k > 0 {
                    out.push(b',');
                }
                match p {
                    Some(p) => {
                        for (c, v) in p.iter().enumerate() {
                            if c > 0 {
                                out.push(b',');
                            }
                            json_f64(out, (v * 10.0).round() / 10.0);
                        }
                    }
                    None => out.extend_from_slice(b"null,null,null"),
                }
            }
            out.push(b']');
            if out.len() > 1 << 16 {
                w.write_all(out)?;
                out.clear();
            }
        }
        out.extend_from_slice(b"]}");
        Ok(())
    }
}

fn title_element(title: &str) -> String {
    let escaped = title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    format!("<title>mmm view: {escaped}</title>")
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn the_page_embeds_the_scene_and_loads_nothing() {
        let track = Track {
            name: "a</script>".into(),
            points: vec!["p".into(), "q".into()],
            parents: vec![None, Some(0)],
            times_s: vec![0.0, 0.5],
            positions_mm: vec![Some([1.0, 2.0, 3.04]), None, Some([0.0; 3]), Some([1.0; 3])],
        };
        let scene = Scene {
            title: "t".into(),
            skeletons: vec![track],
            ..Default::default()
        };
        let json = scene.to_json();
        assert_eq!(json["skeletons"][0]["frames"][0][2], 3.0);
        assert!(json["skeletons"][0]["frames"][0][3].is_null());
        assert_eq!(json["skeletons"][0]["parents"][0], -1);
        let html = scene.to_html();
        assert!(!html.contains(DATA_SLOT) && !html.contains("a</script>"));
        for remote in ["http://", "https://", "src=\"//"] {
            assert!(!html.contains(remote), "{remote}");
        }
    }

    /// The page as it was made before it was streamed: the whole JSON tree, then the template.
    fn page_from_json_tree(scene: &Scene) -> String {
        let data = scene.to_json().to_string().replace("</", "<\\/");
        TEMPLATE
            .replacen(DATA_SLOT, &data, 1)
            .replacen(TITLE_SLOT, &title_element(&scene.title), 1)
    }

    #[test]
    fn the_streamed_page_is_byte_identical_to_the_json_tree_page() {
        let odd = Track {
            name: "m\u{e4}</x> \"q\"\\\n".into(),
            points: vec!["a</b".into(), "\u{1f600}".into(), String::new()],
            parents: vec![None, Some(0), Some(1)],
            times_s: vec![0.0, 1e-7, f64::NAN, 12_345.678_912_3],
            positions_mm: (0..12)
                .map(|k| match k % 4 {
                    0 => None,
                    1 => Some([-0.04, 1e21, 0.05]),
                    2 => Some([-1234.56789, 7.0, f64::MIN_POSITIVE]),
                    _ => Some([0.0, -0.0, 99999.95]),
                })
                .collect(),
        };
        let empty = Track {
            name: "e".into(),
            ..Track::default()
        };
        let scene = Scene {
            title: "t</title>&<".into(),
            skeletons: vec![odd.clone(), empty.clone()],
            markers: vec![odd.clone()],
            robots: vec![empty, odd],
        };
        let (a, b) = (scene.to_html(), page_from_json_tree(&scene));
        let at = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
        assert_eq!(
            a,
            b,
            "first difference at {at}: {:?} vs {:?}",
            &a[at.saturating_sub(40)..(at + 40).min(a.len())],
            &b[at.saturating_sub(40)..(at + 40).min(b.len())]
        );
        assert_eq!(
            Scene::default().to_html(),
            page_from_json_tree(&Scene::default())
        );
    }

    /// Issue 19: a long motion's page holds at most the frame cap, spread over the whole motion
    /// (the page of 176,851 frames took 4.3 GB to make).
    #[test]
    fn a_long_motion_page_is_decimated_to_the_cap_over_the_same_duration() {
        let frames = 3 * MAX_PAGE_FRAMES + 7;
        let sensor = MarkerSensor {
            labels: vec!["A".into(), "B".into()],
            timesteps_s: (0..frames).map(|f| f as f64 / 100.0).collect(),
            positions_mm: (0..2 * frames).map(|k| [k as f64, 0.0, 1.0]).collect(),
            present: vec![true; 2 * frames],
            ..MarkerSensor::default()
        };
        let track = marker_track("m", &sensor);
        assert_eq!(page_stride(frames, 2), 4);
        assert!(track.times_s.len() <= MAX_PAGE_FRAMES);
        assert_eq!(track.positions_mm.len(), 2 * track.times_s.len());
        assert_eq!(track.times_s.last(), Some(&(60_004.0 / 100.0)));
        assert_eq!(
            track.positions_mm[2],
            Some([8.0, 0.0, 1.0]),
            "frame 4, marker A"
        );
        assert!(decimation_note(&track, frames).is_some_and(|n| n.contains("every 4th")));
        // Many points: the point cap decides.
        assert_eq!(page_stride(10_000, 1_000), 5);
        assert!(10_000usize.div_ceil(5) * 1_000 <= MAX_PAGE_POINTS);
        // Short motions are untouched.
        assert_eq!(page_stride(MAX_PAGE_FRAMES, 100), 1);
        let short = Track {
            times_s: vec![0.0, 1.0],
            points: vec!["p".into()],
            parents: vec![None],
            positions_mm: vec![None, Some([1.0; 3])],
            ..Track::default()
        };
        assert_eq!(short.clone().for_page(), short);
        let long = Track {
            times_s: (0..frames).map(|f| f as f64).collect(),
            points: vec!["p".into()],
            parents: vec![None],
            positions_mm: (0..frames).map(|f| Some([f as f64; 3])).collect(),
            ..Track::default()
        };
        let page = long.for_page();
        assert_eq!(page.times_s.len(), frames.div_ceil(4));
        assert_eq!(page.positions_mm[1], Some([4.0; 3]));
    }

    #[test]
    fn a_capture_track_is_the_track_of_its_sensor() {
        let frames = 2 * MAX_PAGE_FRAMES + 1;
        let m = mmm_converters::MarkerMotion {
            labels: vec!["S:A".into(), "x".into(), "S:B".into()],
            kinds: vec![mmm_converters::PointKind::Marker; 3],
            rate_hz: 100.0,
            frames,
            positions: mmm_converters::Positions::F32(
                (0..3 * frames)
                    .map(|k| [k as f32 * 0.37, -1.5, 2.0])
                    .collect(),
            ),
            present: (0..3 * frames).map(|k| k % 5 != 0).collect(),
            ..Default::default()
        };
        for (name, points) in m.subject_groups() {
            let direct = capture_marker_track(&name, &m, &points);
            let via_sensor = marker_track(&name, &m.subject_sensor(&points));
            assert_eq!(direct, via_sensor);
            assert_eq!(direct.times_s.len(), frames.div_ceil(3));
        }
    }
}

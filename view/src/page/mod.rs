//! The motion viewer page (`mmm view`): tracks of named 3-D points over time (the model's
//! skeleton after forward kinematics, recorded markers, robot links), embedded as JSON into one
//! self-contained HTML page (`viewer.html`, hand-written canvas code, no network).
//!
//! A robot is just another [`Track`] with parents: [`crate::robot::page_track`] makes one from a
//! robot's link trajectories.

mod encode;
mod json;
mod of;
mod points;

use mmm::kinematics::motion::{Missing, MotionFk};
use mmm::kinematics::KinematicTree;
use mmm::{MarkerSensor, Motion};

pub use of::{capture, motions, Made};
pub use points::is_model_output;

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
    /// The motion the track belongs to: an index into [`Scene::motions`] (its colour and its
    /// entry in the legend).
    pub motion: usize,
    /// Points that are model outputs rather than markers ([`is_model_output`]): hidden unless the
    /// page's "model outputs" toggle is on. Empty: none.
    pub outputs: Vec<bool>,
    /// Point names: nodes, markers or links.
    pub points: Vec<String>,
    /// Parent point of each point, for the lines drawn between them; `None` for none.
    pub parents: Vec<Option<usize>>,
    /// Time of each frame, s.
    pub times_s: Vec<f64>,
    /// frames × points; `None` where the point is missing in that frame.
    pub positions_mm: Vec<Option<[f64; 3]>>,
    /// Shapes drawn on points (robot links): the point's index and its mesh in the point's frame.
    pub shapes: Vec<(usize, crate::geometry::Mesh)>,
    /// The frames of the points that carry shapes, as the world positions of two points on their
    /// axes: frames × (points with shapes, in order of first shape) × [x tip, y tip], each
    /// [`AXIS_MM`] from the origin. With the origin (in `positions_mm`) they give the rotation.
    pub axes_mm: Vec<Option<[f64; 3]>>,
}

/// How far along its x and y axes a shaped point's frame is sampled ([`Track::axes_mm`]): at
/// 1 mm quantisation, 1 m gives the rotation to 0.06°.
pub const AXIS_MM: f64 = 1000.0;

impl Track {
    /// The points that carry shapes, in order of first shape (the layout of [`Track::axes_mm`]).
    pub fn shaped_points(&self) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        for (p, _) in &self.shapes {
            if !out.contains(p) {
                out.push(*p);
            }
        }
        out
    }
}

/// A motion as the legend lists it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MotionEntry {
    /// The motion's or subject's name.
    pub name: String,
    /// `human`, `robot`, `object` or `markers` (a capture's subject).
    pub kind: String,
}

/// A labelled instant on the time slider, in the scene's time base (s).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PageEvent {
    /// When, s.
    pub time_s: f64,
    /// What, e.g. `Foot Strike`.
    pub label: String,
    /// The side or context (`Left`, `Right`), empty where absent.
    pub context: String,
}

/// A chart drawn under the 3-D view, its cursor following playback.
#[derive(Debug, Clone, PartialEq)]
pub struct PagePlot {
    /// The curves.
    pub chart: crate::chart::Chart,
    /// True when the chart's x axis is time in s (the scene's time base); false when it is a
    /// frame number of the first motion.
    pub x_is_time: bool,
}

fn every_kth_frame<T: Copy>(values: &[T], per_frame: usize, k: usize) -> Vec<T> {
    values
        .chunks(per_frame.max(1))
        .step_by(k)
        .flatten()
        .copied()
        .collect()
}

impl PagePlot {
    /// A chart on the page: its x axis is time when it is labelled so (`time (s)`), else frames.
    pub fn of(chart: crate::chart::Chart) -> PagePlot {
        let x_is_time = chart.x_label.starts_with("time");
        PagePlot { chart, x_is_time }
    }
}

/// What a page shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// The page's title (the input's file name).
    pub title: String,
    /// The motions, in the legend's order; tracks refer to them by index.
    pub motions: Vec<MotionEntry>,
    /// Events shown on the time slider, in time order.
    pub events: Vec<PageEvent>,
    /// Charts under the view.
    pub plots: Vec<PagePlot>,
    /// Skeletons: the nodes of a model after forward kinematics, lines to parents.
    pub skeletons: Vec<Track>,
    /// Recorded markers, without lines.
    pub markers: Vec<Track>,
    /// Robot links, lines to parent links ([`crate::robot::page_track`]).
    pub robots: Vec<Track>,
}

/// The skeleton of a motion: the nodes of `tree` after forward kinematics, lines to parents;
/// a node at its parent's origin (the 2nd and 3rd joint of a ball joint) is left out, its
/// children drawn from the parent. A frame without FK (missing values) is a gap. Only the frames
/// a page shows are kept ([`page_stride`]); also returns the motion's frame count.
pub fn skeleton_track(motion: &Motion, tree: &KinematicTree) -> (Track, usize) {
    let t = motion.joint_trajectory();
    let nodes = tree.nodes();
    let (kept_nodes, parents) = distinct_nodes(tree);
    let stride = page_stride(t.frames(), kept_nodes.len());
    let kept = t.frames().div_ceil(stride);
    let mut positions_mm = Vec::with_capacity(kept * kept_nodes.len());
    MotionFk::new(tree, &t, Missing::Origin).for_each(|frame| match frame.fk {
        _ if frame.index % stride != 0 => {}
        Some(ws) => positions_mm.extend(kept_nodes.iter().map(|&n| {
            let p = ws.node_origin_mm(n);
            Some([p.x, p.y, p.z])
        })),
        None => positions_mm.extend(std::iter::repeat_n(None, kept_nodes.len())),
    });
    let track = Track {
        name: motion.name.clone(),
        points: kept_nodes.iter().map(|&n| nodes[n].name.clone()).collect(),
        parents,
        times_s: t.timesteps_s.iter().step_by(stride).copied().collect(),
        positions_mm,
        ..Track::default()
    };
    (track, t.frames())
}

/// The nodes a skeleton draws (indices into the tree) and each one's parent among them: a node
/// with no offset from its parent's joint frame and no prismatic joint always sits at its
/// parent's origin, so it is merged into it.
fn distinct_nodes(tree: &KinematicTree) -> (Vec<usize>, Vec<Option<usize>>) {
    let nodes = tree.nodes();
    // For each tree node, the kept node it is drawn as.
    let mut drawn_as = vec![0usize; nodes.len()];
    let mut kept = Vec::new();
    let mut parents = Vec::new();
    for (n, node) in nodes.iter().enumerate() {
        let at_parent = node.pre_transform_mm.translation.vector.norm() < 1e-9
            && !matches!(node.joint, mmm::kinematics::JointKind::Prismatic { .. });
        match node.parent {
            Some(p) if at_parent => drawn_as[n] = drawn_as[p],
            parent => {
                drawn_as[n] = kept.len();
                kept.push(n);
                parents.push(parent.map(|p| drawn_as[p]));
            }
        }
    }
    (kept, parents)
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
        outputs: sensor.labels.iter().map(|l| is_model_output(l)).collect(),
        ..Track::default()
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
        outputs: points
            .iter()
            .map(|&p| {
                markers.kinds.get(p) == Some(&mmm_converters::PointKind::ModeledMarker)
                    || is_model_output(&markers.labels[p])
            })
            .collect(),
        ..Track::default()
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
            self.positions_mm = every_kth_frame(&self.positions_mm, n, stride);
            let axes = 2 * self.shaped_points().len();
            if axes > 0 && self.axes_mm.len() == frames * axes {
                self.axes_mm = every_kth_frame(&self.axes_mm, axes, stride);
            }
        }
        self
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A track's positions as the page decodes them.
    fn positions_on_page(track: &serde_json::Value) -> Vec<Option<[f64; 3]>> {
        let bytes = json::unbase64(track["data"].as_str().unwrap());
        let points = track["points"].as_array().unwrap().len();
        encode::decode(&bytes, points).unwrap()
    }

    #[test]
    fn the_page_embeds_the_scene_and_loads_nothing() {
        let track = Track {
            name: "a</script>".into(),
            points: vec!["p".into(), "q".into()],
            parents: vec![None, Some(0)],
            times_s: vec![0.0, 0.5],
            positions_mm: vec![Some([1.0, 2.0, 3.04]), None, Some([0.0; 3]), Some([1.0; 3])],
            outputs: vec![false, true],
            motion: 0,
            ..Track::default()
        };
        let scene = Scene {
            title: "t</title>&<".into(),
            skeletons: vec![track.clone()],
            motions: vec![MotionEntry {
                name: "m".into(),
                kind: "human".into(),
            }],
            events: vec![PageEvent {
                time_s: 0.25,
                label: "Foot Strike".into(),
                context: "Left".into(),
            }],
            ..Default::default()
        };
        let html = scene.to_html();
        assert!(!html.contains("/*MMM_VIEW_DATA*/") && !html.contains("a</script>"));
        assert!(html.contains("<title>mmm view: t&lt;/title&gt;&amp;&lt;</title>"));
        for remote in ["http://", "https://", "src=\"//"] {
            assert!(!html.contains(remote), "{remote}");
        }
        let data = json::data_of(&html);
        let on_page = &data["skeletons"][0];
        assert_eq!(on_page["name"], "a</script>");
        assert_eq!(on_page["parents"], serde_json::json!([-1, 0]));
        assert_eq!(on_page["outputs"], serde_json::json!([1]));
        assert_eq!(
            (on_page["t0"].as_f64(), on_page["dt"].as_f64()),
            (Some(0.0), Some(0.5))
        );
        assert_eq!(
            positions_on_page(on_page),
            vec![Some([1.0, 2.0, 3.0]), None, Some([0.0; 3]), Some([1.0; 3])]
        );
        assert_eq!(data["events"][0]["label"], "Foot Strike");
        assert_eq!(data["motions"][0]["kind"], "human");
        // Uneven times are written out.
        let uneven = Scene {
            markers: vec![Track {
                times_s: vec![0.0, 0.1, 0.35],
                points: vec!["p".into()],
                parents: vec![None],
                positions_mm: vec![Some([1.0; 3]); 3],
                ..Track::default()
            }],
            ..Scene::default()
        };
        let data = json::data_of(&uneven.to_html());
        assert_eq!(
            data["markers"][0]["times"],
            serde_json::json!([0.0, 0.1, 0.35])
        );
        assert_eq!(
            json::data_of(&Scene::default().to_html())["robots"],
            serde_json::json!([])
        );
    }

    /// Shapes go on the page with their points' frames (two axis points per shaped point).
    #[test]
    fn shapes_and_their_frames_are_on_the_page() {
        let frames = 3 * MAX_PAGE_FRAMES;
        let track = Track {
            points: vec!["a".into(), "b".into()],
            parents: vec![None, Some(0)],
            times_s: (0..frames).map(|f| f as f64).collect(),
            positions_mm: vec![Some([0.0; 3]); 2 * frames],
            shapes: vec![(1, crate::geometry::box_mesh([10.0, 20.0, 30.0]))],
            axes_mm: (0..2 * frames)
                .map(|k| Some([(k / 2) as f64, 0.0, AXIS_MM]))
                .collect(),
            ..Track::default()
        }
        .for_page();
        assert_eq!(track.axes_mm.len(), 2 * track.times_s.len());
        assert_eq!(track.axes_mm[2], Some([3.0, 0.0, AXIS_MM]), "frame 3 kept");
        let scene = Scene {
            robots: vec![track.clone()],
            ..Scene::default()
        };
        let data = json::data_of(&scene.to_html());
        let robot = &data["robots"][0];
        assert_eq!(robot["shapes"][0]["point"], 1);
        assert_eq!(robot["shapes"][0]["f"].as_array().unwrap().len(), 36);
        let axes = encode::decode(&json::unbase64(robot["axes"].as_str().unwrap()), 2).unwrap();
        assert_eq!(axes, track.axes_mm);
    }

    /// A track longer than one streamed piece decodes whole (pieces of base64 concatenate).
    #[test]
    fn a_long_track_survives_streaming() {
        let frames = 70_000;
        let track = Track {
            times_s: (0..frames).map(|f| f as f64 * 0.01).collect(),
            points: vec!["p".into()],
            parents: vec![None],
            positions_mm: (0..frames)
                .map(|f| (f % 7 != 0).then_some([f as f64, -(f as f64) * 3.0, 1.0]))
                .collect(),
            ..Track::default()
        };
        let scene = Scene {
            markers: vec![track.clone()],
            ..Scene::default()
        };
        let data = json::data_of(&scene.to_html());
        assert_eq!(positions_on_page(&data["markers"][0]), track.positions_mm);
        assert_eq!(encode::STEP_MM, 1.0);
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
            labels: vec!["S:A".into(), "x".into(), "S:LFEO".into()],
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
            if name == "S" {
                assert_eq!(direct.outputs, vec![false, true], "LFEO is a PiG output");
            }
        }
    }

    #[test]
    fn a_skeleton_draws_each_joint_centre_once() {
        let file =
            mmm::xml::from_bytes(include_bytes!("../../../tests/fixtures/wave.xml")).unwrap();
        let motion = &file.motions[0];
        let (tree, _) = mmm::model::human_model(motion, None);
        let (track, frames) = skeleton_track(motion, &tree);
        assert_eq!(track.times_s.len(), frames);
        assert!(
            track.points.len() < tree.nodes().len(),
            "co-located nodes merged"
        );
        let n = track.points.len();
        for frame in track.positions_mm.chunks(n).take(3) {
            for (k, p) in track.parents.iter().enumerate() {
                let (Some(p), Some(a)) = (p, frame[k]) else {
                    continue;
                };
                let b = frame[*p].unwrap();
                let gap = (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt();
                assert!(gap > 1e-6, "{} sits on its parent", track.points[k]);
            }
        }
    }
}

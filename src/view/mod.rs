//! The data of `mmm view`: tracks of named 3-D points over time (the model's skeleton after forward
//! kinematics, recorded markers, robot links), embedded as JSON into one self-contained HTML page
//! (`viewer.html`, hand-written canvas code, no network).
//!
//! A robot is just another [`Track`] with parents: the robots crate fills one per robot from its
//! link positions (see `Scene::robots`).

use mmm::convert::{forward_each_frame, AbsentRoot};
use mmm::kinematics::KinematicTree;
use mmm::{MarkerSensor, Motion};
use serde_json::{json, Value};

const TEMPLATE: &str = include_str!("viewer.html");
const DATA_SLOT: &str = "/*MMM_VIEW_DATA*/null";

/// Named points over time, world frame, mm (MMM's z-up frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    pub name: String,
    pub points: Vec<String>,
    /// Parent point of each point, for the lines drawn between them; `None` for none.
    pub parents: Vec<Option<usize>>,
    pub times_s: Vec<f64>,
    /// frames × points; `None` where the point is missing in that frame.
    pub positions_mm: Vec<Option<[f64; 3]>>,
}

/// What a page shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    pub title: String,
    pub skeletons: Vec<Track>,
    pub markers: Vec<Track>,
    /// Robot links (name, parent, positions): filled by the robots crate at merge.
    pub robots: Vec<Track>,
}

/// The skeleton of a motion: every node of `tree` after forward kinematics, lines to parents.
pub fn skeleton_track(motion: &Motion, tree: &KinematicTree) -> Track {
    let t = motion.joint_trajectory();
    let nodes = tree.nodes();
    let mut positions_mm = Vec::with_capacity(t.frames() * nodes.len());
    forward_each_frame(tree, &t, AbsentRoot::AtOrigin, |_, fk| match fk {
        Some(ws) => positions_mm.extend((0..nodes.len()).map(|n| {
            let p = ws.node_origin_mm(n);
            Some([p.x, p.y, p.z])
        })),
        None => positions_mm.extend(std::iter::repeat_n(None, nodes.len())),
    });
    Track {
        name: motion.name.clone(),
        points: nodes.iter().map(|n| n.name.clone()).collect(),
        parents: nodes.iter().map(|n| n.parent).collect(),
        times_s: t.timesteps_s,
        positions_mm,
    }
}

/// Recorded markers as a track without lines.
pub fn marker_track(name: &str, sensor: &MarkerSensor) -> Track {
    let n = sensor.labels.len();
    let positions_mm = (0..sensor.frames())
        .flat_map(|f| (0..n).map(move |l| sensor.position_mm(f, l)))
        .map(|p| p.filter(|p| p.iter().all(|v| v.is_finite())))
        .collect();
    Track {
        name: name.to_string(),
        points: sensor.labels.clone(),
        parents: vec![None; n],
        times_s: sensor.timesteps_s.clone(),
        positions_mm,
    }
}

impl Track {
    /// `{"name", "points", "parents", "times", "frames": [[x, y, z, …] per frame]}`; positions
    /// rounded to 0.1 mm, a missing point as nulls.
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
    /// end the script element.
    pub fn to_html(&self) -> String {
        let data = self.to_json().to_string().replace("</", "<\\/");
        TEMPLATE.replacen(DATA_SLOT, &data, 1).replacen(
            "<title>mmm view</title>",
            &title_element(&self.title),
            1,
        )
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
}

//! Labelled instants of a motion (a capture's gait events: `Foot Strike`, `Foot Off`) and the
//! capture time at which the motion starts, kept in an MMM file as an `Events` sensor.
//!
//! MMM defines no sensor for events, so this one is ours. Readers that do not know it (MMMTools)
//! skip an unknown sensor type; our reader keeps it verbatim, so it survives every round trip:
//!
//! ```xml
//! <Sensor type="Events" version="1.0" name="capture events">
//!   <Configuration>
//!     <FirstFrame>148</FirstFrame>            <!-- the capture's number of the motion's first frame -->
//!     <TimeOffset unit="s">1.47</TimeOffset>  <!-- capture time of the motion's timestep 0 -->
//!   </Configuration>
//!   <Data>
//!     <Event timestep="0.06" label="Foot Strike" context="Right" subject="BELT_C" icon="1"/>
//!   </Data>
//! </Sensor>
//! ```
//!
//! Event timesteps are in the motion's time base, so they line up with its frames; the capture's
//! own time of an event is `timestep + TimeOffset`.
//!
//! ```
//! use mmm::events::{Event, EventSensor};
//! let events = EventSensor {
//!     first_frame: Some(148),
//!     time_offset_s: 1.47,
//!     events: vec![Event { label: "Foot Strike".into(), time_s: 0.06, ..Event::default() }],
//! };
//! let sensor = events.to_sensor();
//! assert_eq!(EventSensor::from_sensor(&sensor), Some(events));
//! ```

use crate::element::{XmlElement, XmlNode};
use crate::motion::Sensor;

/// The `type` of the sensor.
pub const SENSOR_TYPE: &str = "Events";

/// A labelled instant. Serialises as `{label, time_s, context, subject, icon_id}`, empty fields
/// left out.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Event {
    /// What happened, e.g. `Foot Strike` (C3D `EVENT:LABELS`).
    pub label: String,
    /// Seconds. In a capture: in the capture's time base (its frame 1 at 0 s); in an
    /// [`EventSensor`]: in the motion's time base.
    pub time_s: f64,
    /// The side or context (C3D `EVENT:CONTEXTS`: `Left`, `Right`, `General`); empty where absent.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub context: String,
    /// The subject the event belongs to (C3D `EVENT:SUBJECTS`); empty where absent.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub subject: String,
    /// The display icon (C3D `EVENT:ICON_IDS`), where present.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub icon_id: Option<i32>,
}

/// The events of a motion and where the motion starts in its capture.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EventSensor {
    /// The capture's (1-based) number of the motion's first frame (C3D
    /// `TRIAL:ACTUAL_START_FIELD`), when the capture numbers its frames.
    pub first_frame: Option<u64>,
    /// Capture time of the motion's timestep 0, s.
    pub time_offset_s: f64,
    /// In time order, times in the motion's time base.
    pub events: Vec<Event>,
}

impl EventSensor {
    /// The sensor as an MMM `<Sensor type="Events">` element.
    pub fn to_sensor(&self) -> Sensor {
        let mut configuration = XmlElement::new("Configuration");
        if let Some(frame) = self.first_frame {
            let first = text_element("FirstFrame", frame.to_string());
            configuration.children.push(XmlNode::Element(first));
        }
        let mut offset = text_element("TimeOffset", number(self.time_offset_s));
        offset.attributes.push(("unit".into(), "s".into()));
        configuration.children.push(XmlNode::Element(offset));
        let mut data = XmlElement::new("Data");
        data.children = self.events.iter().map(event_element).collect();
        let mut sensor = XmlElement::new("Sensor");
        sensor.attributes = vec![
            ("type".into(), SENSOR_TYPE.into()),
            ("version".into(), "1.0".into()),
            ("name".into(), "capture events".into()),
        ];
        sensor.children = vec![XmlNode::Element(configuration), XmlNode::Element(data)];
        Sensor::Other(sensor)
    }

    /// The events of an `Events` sensor; `None` for any other sensor. Events without a readable
    /// `timestep` are left out.
    pub fn from_sensor(sensor: &Sensor) -> Option<EventSensor> {
        let Sensor::Other(e) = sensor else {
            return None;
        };
        if e.attribute("type") != Some(SENSOR_TYPE) {
            return None;
        }
        let configuration = e.child("Configuration");
        let value = |name: &str| configuration.and_then(|c| c.child(name)).map(|v| v.text());
        let events = e
            .child("Data")
            .into_iter()
            .flat_map(|d| d.children_named("Event"))
            .filter_map(read_event)
            .collect();
        Some(EventSensor {
            first_frame: value("FirstFrame").and_then(|t| t.trim().parse().ok()),
            time_offset_s: value("TimeOffset")
                .and_then(|t| t.trim().parse().ok())
                .filter(|t: &f64| t.is_finite())
                .unwrap_or(0.0),
            events,
        })
    }
}

fn text_element(name: &str, text: String) -> XmlElement {
    let mut e = XmlElement::new(name);
    e.children.push(XmlNode::Text(text));
    e
}

fn number(x: f64) -> String {
    let mut out = Vec::new();
    crate::xml::format_f64(&mut out, x);
    String::from_utf8(out).unwrap_or_default()
}

fn event_element(event: &Event) -> XmlNode {
    let mut e = XmlElement::new("Event");
    e.attributes.push(("timestep".into(), number(event.time_s)));
    e.attributes.push(("label".into(), event.label.clone()));
    for (key, value) in [("context", &event.context), ("subject", &event.subject)] {
        if !value.is_empty() {
            e.attributes.push((key.into(), value.clone()));
        }
    }
    if let Some(icon) = event.icon_id {
        e.attributes.push(("icon".into(), icon.to_string()));
    }
    XmlNode::Element(e)
}

fn read_event(e: &XmlElement) -> Option<Event> {
    let text = |key: &str| e.attribute(key).unwrap_or_default().to_string();
    Some(Event {
        time_s: e
            .attribute("timestep")?
            .trim()
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite())?,
        label: text("label"),
        context: text("context"),
        subject: text("subject"),
        icon_id: e.attribute("icon").and_then(|i| i.trim().parse().ok()),
    })
}

impl crate::Motion {
    /// The motion's `Events` sensor, if it has one.
    pub fn events(&self) -> Option<EventSensor> {
        self.sensors.iter().find_map(EventSensor::from_sensor)
    }
}

//! MMM motion XML: legacy and 2.0, read by a streaming parser and written back losslessly.

mod element;

pub use element::{XmlElement, XmlNode};

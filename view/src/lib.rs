#![warn(missing_docs)]
//! # mmm-view — what the MMM suite shows a person
//!
//! The presentation layer between the motion libraries and the `mmm` command; it never prints
//! (notes such as [`page::decimation_note`] are returned).
//!
//! - [`page`]: the motion viewer (`mmm view`): skeletons after forward kinematics, markers and
//!   robot links as [`page::Track`]s of a [`page::Scene`], written as one self-contained HTML
//!   page (canvas code, no network) over [`std::io::Write`].
//! - [`chart`]: line charts (`mmm plot`): a [`chart::Chart`] of named series written as SVG or
//!   PNG over [`std::io::Write`]; the charts of a motion's joint angles and of a report's
//!   per-frame errors.
//! - [`geometry`]: robot links' shapes (URDF visuals, MJCF geoms; primitives and STL/OBJ meshes
//!   beside the model, decimated) as small meshes for the page.
//! - [`robot`]: a robot motion's [`mmm_robots::LinkTrajectories`] as a page track and as the
//!   MCAP scene of `mmm convert … -o .mcap`.
//!
//! ```
//! use mmm_view::chart::{Chart, Series};
//!
//! let chart = Chart {
//!     title: "knee".into(),
//!     x_label: "time (s)".into(),
//!     y_label: "angle (deg)".into(),
//!     series: vec![Series {
//!         name: "RKx_joint".into(),
//!         x: vec![0.0, 0.5, 1.0],
//!         y: vec![0.0, 40.0, 5.0],
//!     }],
//! };
//! let mut svg = Vec::new();
//! chart.write_svg(&mut svg)?;
//! let svg = String::from_utf8(svg).expect("SVG is text");
//! assert!(svg.starts_with("<svg") && svg.contains("RKx_joint"));
//! # Ok::<(), std::io::Error>(())
//! ```

pub mod chart;
pub mod geometry;
pub mod page;
pub mod robot;

#![warn(missing_docs)]
//! # mmm-converters — capture files in, MMM out
//!
//! Readers for motion-capture files and a C3D writer, on top of the [`mmm`] motion model:
//!
//! | format | module | detected by |
//! |---|---|---|
//! | C3D (Intel, DEC, MIPS; int and float) | [`c3d`] | byte 2 = `0x50` after optional leading zeros |
//! | OpenSim TRC | [`trc`] | `PathFileType` on line 1 |
//! | Vicon Nexus CSV | [`text::vicon_csv`] | `Trajectories` section title |
//! | Qualisys QTM TSV | [`text::qualisys_tsv`] | `NO_OF_FRAMES` / `FILE_VERSION` |
//! | OptiTrack Motive CSV | [`text::motive_csv`] | `Format Version,` |
//! | KTH handover CSV | [`text::kth`] | `time,x_<subject>_<marker>,…` |
//! | generic wide CSV + TOML column map | [`text::generic_csv`] | explicit only |
//!
//! Every reader yields a [`MarkerMotion`] (labels as stored, file units, presence mask, point kinds,
//! analog channels, events); [`capture::read`] detects the format and wraps it in a [`Capture`].
//! Errors are [`CaptureError`]s naming the file, the place and the problem; no input makes a reader
//! panic, and readers never modify their input.
//!
//! Marker fitting (crate `mmm-fit`) takes MMM marker sensors in mm: one subject's from
//! [`MarkerMotion::subject`], every marker of a capture from [`MarkerMotion::to_marker_sensor`].

#![forbid(unsafe_code)]

pub mod axes;
pub mod bvh;
pub mod c3d;
pub mod capture;
mod capture_summary;
pub mod error;
pub mod export;
#[doc(hidden)]
pub mod fuzz;
pub mod marker;
pub mod mcap;
pub mod motion_csv;
pub mod npz;
pub mod probe;
pub mod subject;
pub mod text;
pub mod trc;
pub mod unitree_csv;

pub use capture::{Capture, Format};
pub use capture_summary::CaptureSummary;
pub use error::{CaptureError, ParseError, Place};
pub use marker::{Analog, Event, LengthUnit, MarkerMotion, PointKind, Positions};
pub use subject::{CaptureSubject, SubjectError};

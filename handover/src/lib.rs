#![warn(missing_docs)]
//! # mmm-handover — a hierarchical human motion database for human-to-robot handover
//!
//! Implements the binary-tree / node-transition-graph motion database of Yamane, Yamaguchi and
//! Nakamura ([Y09], RSS 2009) and its handover extension by Yamane, Revfi and Asfour ([Y13], ICRA
//! 2013): observe the passer, synthesise the receiver in real time. Motions come in and go out as
//! MMM [`mmm::MotionFile`]s with `MoCapMarker` sensors; motions given only as joint angles get the
//! reference model's virtual markers by FK, and a receiver with joint data is synthesised with joint
//! angles too (`Kinematic` sensor).
//!
//! - [`state`]: passer/receiver states (marker positions + velocities), normalisation, marker sets.
//! - [`tree`]: PCA split with the Kittler–Illingworth minimum-error threshold, equal-depth layers.
//! - [`graph`]: global and per-clip transition graphs per layer.
//! - [`search`]: top-down DP search (Eq. 1), sliding window with m candidates (Eq. 2–3).
//! - [`synth`]: Eq. 4 non-negative weights (`mmm::solve::Nnls`) → receiver pose; streaming and batch.
//! - [`db`]: building, the versioned checksummed file, [`Database::summary`] (what `mmm info` shows).
//! - [`recognize`]: motion recognition, state estimation and prediction of [Y09].
//! - [`promp`]: Interaction ProMP with phase estimation, the peer method of the evaluation.
//! - [`mod@evaluate`]: leave-one-out / grouped evaluation against IProMP and two baselines, with
//!   bootstrap intervals.
//!
//! ```
//! use mmm_handover::{build, synthesize, synthetic, BuildParams, Database, SynthParams};
//! let clips = synthetic::clips(12, 40, 5);
//! let db = build(&clips[1..], "passer", "receiver", &BuildParams::default()).unwrap();
//! let db = Database::from_bytes(&db.to_bytes()).unwrap();
//! let (receiver, report) = synthesize(&db, &clips[0].1, &SynthParams::default()).unwrap();
//! assert_eq!(receiver.motions[0].name, "receiver");
//! assert!(report.rmse_mm.unwrap() < 150.0);
//! ```
//!
//! ## References
//!
//! - **\[Y09\]** K. Yamane, Y. Yamaguchi, Y. Nakamura: *Human Motion Database with a Binary Tree
//!   and Node Transition Graphs*. Robotics: Science and Systems (RSS), 2009.
//! - **\[Y13\]** K. Yamane, M. Revfi, T. Asfour: *Synthesizing Object Receiving Motions of
//!   Humanoid Robots with Human Motion Database*. IEEE International Conference on Robotics and
//!   Automation (ICRA), 2013.
//!
//! [Y09]: #references
//! [Y13]: #references

#![forbid(unsafe_code)]

pub mod db;
pub mod error;
pub mod evaluate;
pub mod graph;
mod linalg;
pub mod promp;
pub mod recognize;
pub mod search;
pub mod state;
pub mod synth;
pub mod synthetic;
pub mod tree;

pub use db::{build, BuildParams, ClipInfo, Database, Meta, Summary};
pub use error::{Error, Result};
pub use evaluate::{evaluate, evaluate_held_out, EvalParams, Evaluation, Method};
pub use promp::{Ipromp, PhaseEstimate, Promp, PrompParams};
pub use search::{Candidate, SearchParams, SlidingSearch};
pub use state::MarkerSelection;
pub use synth::{synthesize, ReceiverPose, Report, SynthParams, Synthesizer};
pub use tree::TreeParams;

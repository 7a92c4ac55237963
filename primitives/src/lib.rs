//! Action representation over MMM motions, after the KIT work the suite is built on.
//!
//! - [`dmp`]: dynamic movement primitives (Ijspeert, Nakanishi & Schaal 2002, and the 2013 variant
//!   that scales the forcing term independently of the goal offset): learn from one or several
//!   demonstrations, reproduce towards a new start, goal and duration, segment a motion into
//!   point-to-point primitives.
//! - [`hmm`]: continuous left-right hidden Markov models over the key points of several
//!   demonstrations (Baum–Welch, Viterbi; hmmlearn's estimates).
//! - [`keypoints`]: key points of each demonstration, their alignment to the states of one HMM,
//!   the common key points every demonstration visits, and the motion through them.
//!
//! The crate works on sampled channels (frames × channels arrays with their time stamps); it knows
//! nothing of file formats, robots or the command line.

pub mod dmp;
pub mod hmm;
pub mod keypoints;

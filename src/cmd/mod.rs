//! One module per subcommand.

pub mod batch;
pub mod capture;
pub mod convert;
pub mod demo;
pub mod export;
pub mod fit;
pub mod handover;
pub mod info;
pub mod input;
pub mod plot;
pub mod retarget;
pub mod robot_motion;
pub mod robots;
pub mod validate;
pub mod view;

//! One module per subcommand.

pub mod batch;
pub mod capture;
pub mod convert;
pub mod demo;
pub mod handover;
pub mod info;
pub mod input;
pub mod plot;
pub mod validate;
pub mod view;

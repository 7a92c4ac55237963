//! One module per subcommand.

pub mod convert;
pub mod capture;
pub mod demo;
pub mod info;
pub mod input;
pub mod validate;

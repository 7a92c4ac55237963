//! `mmm demo -o DIR`: the embedded example motion and what the suite makes of it.

use std::path::PathBuf;

use crate::exit::{self, Outcome};

#[derive(clap::Args)]
pub struct Args {
    /// Folder to write into (created if needed).
    #[arg(short, long, default_value = "mmm-demo")]
    pub output: PathBuf,
}

pub fn run(_args: Args) -> exit::Result {
    Ok(Outcome::Ok)
}

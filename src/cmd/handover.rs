//! `mmm handover build|synthesize|evaluate`: the handover motion database of the seed papers.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mmm::MotionFile;
use mmm_converters::export::OutputFormat;
use mmm_handover::{BuildParams, Database, EvalParams, MarkerSelection, Method, SynthParams};

use super::input::{self, InputKind};
use crate::exit::{self, Outcome};
use crate::output::write_atomically;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(clap::Subcommand)]
pub enum Command {
    /// Build a database from motions that each hold a passer and a receiver.
    Build(BuildArgs),
    /// Synthesise the receiver for an observed passer motion.
    Synthesize(SynthArgs),
    /// Leave-one-out (or per group) build-and-synthesise against Interaction ProMP and two baselines.
    Evaluate(EvalArgs),
}

#[derive(clap::Args)]
pub struct BuildArgs {
    /// MMM files or capture files (KTH handover CSVs), or folders of them.
    #[arg(required = true)]
    pub motions: Vec<PathBuf>,
    /// The database file to write.
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub roles: Roles,
    /// Fewest frames a tree node may hold.
    #[arg(long)]
    pub min_frames: Option<usize>,
    /// Passer markers in the state: all, arm, or a comma-separated list.
    #[arg(long, default_value = "all")]
    pub markers: String,
}

#[derive(clap::Args)]
pub struct Roles {
    /// Name of the passer motion in each file.
    #[arg(long)]
    pub passer: String,
    /// Name of the receiver motion in each file.
    #[arg(long)]
    pub receiver: String,
}

#[derive(clap::Args)]
pub struct SynthArgs {
    /// The database.
    pub db: PathBuf,
    /// The observed motion (holding the passer; the true receiver too, for the error figures).
    pub observed: PathBuf,
    /// The synthesised receiver, MMM 2.0 (.xml).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Sliding-window length, seconds.
    #[arg(long, default_value_t = 0.1)]
    pub window_s: f64,
    /// Weight of the consistency term.
    #[arg(long, default_value_t = 0.1)]
    pub wc: f64,
    /// Candidate transitions kept per window.
    #[arg(long, default_value_t = 10)]
    pub m: usize,
    /// Write the report JSON here.
    #[arg(long)]
    pub report: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct EvalArgs {
    /// MMM files or capture files (KTH handover CSVs), or folders of them.
    #[arg(required = true)]
    pub motions: Vec<PathBuf>,
    #[command(flatten)]
    pub roles: Roles,
    /// Leave out together the clips whose names give the same key (first capture group), e.g. `^(P\d+)_`.
    #[arg(long)]
    pub group_by: Option<String>,
    /// Held-out protocol: test on these motions (files or folders), each group against a database
    /// of the MOTIONS of the other groups (needs --group-by).
    #[arg(long, num_args = 1..)]
    pub test: Vec<PathBuf>,
    /// Methods compared on the same folds, comma-separated: database, database+ipromp (the two
    /// blended), ipromp (Interaction ProMP, estimated phase), ipromp-oracle (duration given), mean
    /// (mean trajectory, duration given), knn.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "database,database+ipromp,ipromp,ipromp-oracle,mean,knn"
    )]
    pub methods: Vec<String>,
    /// Print the evaluation as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> exit::Result {
    match args.command {
        Command::Build(a) => build(a),
        Command::Synthesize(a) => synthesize(a),
        Command::Evaluate(a) => evaluate(a),
    }
}

fn build(args: BuildArgs) -> exit::Result {
    let clips = load_clips(&args.motions)?;
    let mut params = BuildParams {
        markers: args
            .markers
            .parse::<MarkerSelection>()
            .map_err(|e| anyhow::anyhow!("--markers: {e}"))?,
        ..BuildParams::default()
    };
    if let Some(n) = args.min_frames {
        params.tree.min_frames = n;
    }
    let db = mmm_handover::build(&clips, &args.roles.passer, &args.roles.receiver, &params)?;
    write_atomically(&args.output, |w| Ok(w.write_all(&db.to_bytes())?))?;
    exit::print(&format!(
        "{}: {} clips, {} frames, {} layers\n",
        args.output.display(),
        clips.len(),
        db.frames(),
        db.summary().layers
    ));
    Ok(Outcome::Ok)
}

fn synthesize(args: SynthArgs) -> exit::Result {
    if OutputFormat::of_path(&args.output) != Some(OutputFormat::Xml) {
        return Err(exit::usage(format!(
            "{}: handover synthesize writes the receiver as an MMM motion (.xml); convert it on \
             with `mmm convert RECEIVER.xml -o OUT.csv --csv markers`",
            args.output.display()
        )));
    }
    let db = Database::load(&args.db)?;
    let observed = load_motion_file(&args.observed)?;
    let mut params = SynthParams {
        window_s: args.window_s,
        ..SynthParams::default()
    };
    params.search.wc = args.wc;
    params.search.m = args.m;
    let (receiver, report) = mmm_handover::synthesize(&db, &observed, &params)?;
    write_atomically(&args.output, |w| {
        Ok(mmm::xml::write(&receiver, w, mmm::Format::V2)?)
    })?;
    let json = serde_json::to_string_pretty(&report)?;
    match &args.report {
        Some(path) => write_atomically(path, |w| Ok(w.write_all(json.as_bytes())?))?,
        None => exit::print(&format!("{json}\n")),
    }
    Ok(Outcome::Ok)
}

fn evaluate(args: EvalArgs) -> exit::Result {
    let clips = load_clips(&args.motions)?;
    let methods = args
        .methods
        .iter()
        .map(|m| m.parse::<Method>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| exit::usage(format!("--methods: {e}")))?;
    let params = EvalParams {
        group_by: args.group_by,
        methods,
        ..EvalParams::default()
    };
    let (passer, receiver) = (&args.roles.passer, &args.roles.receiver);
    let evaluation = if args.test.is_empty() {
        mmm_handover::evaluate(&clips, passer, receiver, &params)?
    } else {
        let test = load_clips(&args.test)?;
        mmm_handover::evaluate_held_out(&clips, &test, passer, receiver, &params)?
    };
    if args.json {
        exit::print(&format!("{}\n", serde_json::to_string_pretty(&evaluation)?));
    } else {
        exit::print(&format!("{evaluation}\n"));
    }
    Ok(Outcome::Ok)
}

/// Every motion file named or found (recursively, sorted) in the folders named, as `(name, file)`
/// with the file stem as the clip name.
fn load_clips(inputs: &[PathBuf]) -> anyhow::Result<Vec<(String, MotionFile)>> {
    let mut files = Vec::new();
    for input in inputs {
        collect(input, &mut files)?;
    }
    files
        .iter()
        .map(|path| {
            let name = path
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
            Ok((name, load_motion_file(path)?))
        })
        .collect()
}

fn collect(path: &Path, files: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    if !path.is_dir() {
        files.push(path.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
        .with_context(|| format!("cannot read {}", path.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                || matches!(
                    OutputFormat::of_path(p),
                    Some(OutputFormat::Xml | OutputFormat::Csv)
                )
        })
        .collect();
    entries.sort();
    for entry in entries {
        collect(&entry, files)?;
    }
    Ok(())
}

/// An MMM file, or a capture file (e.g. a KTH handover CSV) as its marker motions.
fn load_motion_file(path: &Path) -> anyhow::Result<MotionFile> {
    match input::kind(path)? {
        InputKind::Capture => Ok(super::capture::read(path, None, None)?.to_motion_file()),
        _ => input::read_motions(path),
    }
}

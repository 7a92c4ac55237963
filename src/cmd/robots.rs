//! `mmm robots`: the shipped robots; `mmm robots fk ROBOT --config Q.json`: world pose of every link
//! (and MJCF site).

use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::{Subcommand, ValueEnum};
use serde_json::{json, Map, Value};

use crate::exit::{self, print, Outcome};
use mmm_robots::{load_robot, Configuration, JointValue, MimicMode};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Option<RobotsCommand>,
}

#[derive(Subcommand)]
enum RobotsCommand {
    /// Print the world pose (m, rotation rows) of every link for the joint values in Q.json.
    Fk(FkArgs),
}

#[derive(clap::Args)]
struct FkArgs {
    /// A shipped robot name (see `mmm robots`), a .urdf file, a Simox .xml file or a MuJoCo
    /// MJCF file.
    robot: String,
    /// JSON object `{"joint": value}` (rad, m for prismatic joints); missing joints are 0; an
    /// MJCF free joint takes `[x, y, z, qw, qx, qy, qz]` (m), at rest when missing.
    #[arg(long)]
    config: PathBuf,
    /// `enforce`: mimic joints follow their source (values given for them are ignored);
    /// `independent`: every mimic joint is a joint of its own.
    #[arg(long, value_enum, default_value_t = MimicArg::Enforce)]
    mimic: MimicArg,
}

#[derive(Clone, Copy, ValueEnum)]
enum MimicArg {
    Enforce,
    Independent,
}

pub fn run(args: Args) -> exit::Result {
    match args.command {
        None => list(),
        Some(RobotsCommand::Fk(fk)) => forward(&fk),
    }
}

fn list() -> exit::Result {
    let mut text = format!("{:10} {:>4}  {:13} {}\n", "name", "DoF", "licence", "model");
    for model in mmm_robots::models::SHIPPED {
        let robot = model.load(MimicMode::Enforce)?;
        text.push_str(&format!(
            "{:10} {:>4}  {:13} {} ({})\n",
            model.name,
            robot.dof_count(),
            model.licence,
            model.description,
            model.path
        ));
    }
    print(&text);
    Ok(Outcome::Ok)
}

fn forward(args: &FkArgs) -> exit::Result {
    let mode = match args.mimic {
        MimicArg::Enforce => MimicMode::Enforce,
        MimicArg::Independent => MimicMode::Independent,
    };
    let robot = load_robot(&args.robot, mode)?;
    let text = std::fs::read_to_string(&args.config)
        .with_context(|| format!("cannot read {}", args.config.display()))?;
    let config: Map<String, Value> = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: expected a JSON object {{\"joint\": value}}",
            args.config.display()
        )
    })?;
    let mut values = Vec::with_capacity(config.len());
    for (name, value) in &config {
        let value = match value {
            Value::Array(items) => JointValue::Numbers(
                items
                    .iter()
                    .map(|v| v.as_f64().unwrap_or(f64::NAN))
                    .collect(),
            ),
            _ => match value.as_f64() {
                Some(v) => JointValue::Number(v),
                None => bail!(
                    "{}: joint `{name}`: {value} is not a number",
                    args.config.display()
                ),
            },
        };
        values.push((name.as_str(), value));
    }
    let fk = Configuration::new(&robot, values)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.config.display()))?;
    let mut warnings = fk.warnings;
    warnings.extend(outside_limits(&robot, &fk.q));
    let mut ws = robot.tree().workspace();
    let mut frames = Map::new();
    for (name, pose) in robot.link_poses_from(&fk.base_mm, &fk.q, &mut ws) {
        let p = pose.position_m;
        let r = pose.rotation;
        let rows: Vec<Value> = (0..3)
            .map(|i| json!([r[(i, 0)], r[(i, 1)], r[(i, 2)]]))
            .collect();
        frames.insert(name, json!({"p": [p.x, p.y, p.z], "R": rows}));
    }
    let doc = json!({ "frames": frames });
    print(&format!("{}\n", serde_json::to_string_pretty(&doc)?));
    Ok(Outcome::Warnings(warnings))
}

/// One warning per joint whose value lies outside its limits (the pose is computed as given: a
/// robot could not take it).
fn outside_limits(robot: &mmm_robots::Robot, q: &[f64]) -> Vec<mmm::Warning> {
    let tree = robot.tree();
    let (lo, hi) = (tree.lower_limits(), tree.upper_limits());
    let tolerance = mmm_robots::retarget::LIMIT_TOLERANCE;
    robot
        .joint_names()
        .zip(q)
        .enumerate()
        .filter(|&(d, (_, &v))| v < lo[d] - tolerance || v > hi[d] + tolerance)
        .map(|(d, (name, v))| {
            let message = format!(
                "joint `{name}` = {v} is outside its limits [{}, {}]",
                lo[d], hi[d]
            );
            mmm::Warning::new(mmm::WarningKind::Contradicted, message)
        })
        .collect()
}

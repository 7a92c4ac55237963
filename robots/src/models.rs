//! The robot models shipped in `robots/models/`, compiled into the binary so that `--robot g1`
//! works from any directory. Each has a licence notice and a retargeting profile beside it.

use std::path::{Path, PathBuf};

use crate::profile::Profile;
use crate::robot::{Robot, RobotSource};
use crate::urdf::MimicMode;
use crate::LoadError;

/// The format of a model file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelFormat {
    /// A URDF file.
    Urdf,
    /// A Simox robot XML file, with its `ChildFromRobot` includes.
    Simox,
    /// A MuJoCo MJCF file.
    Mjcf,
}

/// A shipped robot model.
#[derive(Debug, Clone, Copy)]
pub struct ShippedModel {
    /// The name for `--robot`.
    pub name: &'static str,
    /// Other accepted names.
    pub aliases: &'static [&'static str],
    /// One line for listings: maker, model and what it has (DoF, hands).
    pub description: &'static str,
    /// The format of the main file.
    pub format: ModelFormat,
    /// Path of the main file inside `robots/models/`.
    pub path: &'static str,
    /// SPDX licence of the model files.
    pub licence: &'static str,
    /// The full licence notice shipped beside the model.
    pub licence_text: &'static str,
    /// The retargeting profile (TOML).
    pub profile: &'static str,
    /// Every file of the model by path inside `robots/models/` (Simox includes).
    files: &'static [(&'static str, &'static str)],
}

macro_rules! model_file {
    ($path:literal) => {
        ($path, include_str!(concat!("../models/", $path)))
    };
}

/// All shipped models.
pub const SHIPPED: &[ShippedModel] = &[
    ShippedModel {
        name: "g1",
        aliases: &["g1_29dof", "unitree_g1"],
        description: "Unitree G1, 29 DoF (rev 1.0)",
        format: ModelFormat::Urdf,
        path: "g1/g1_29dof_rev_1_0.urdf",
        licence: "BSD-3-Clause",
        licence_text: include_str!("../models/g1/LICENSE"),
        profile: include_str!("../models/g1/profile.toml"),
        files: &[model_file!("g1/g1_29dof_rev_1_0.urdf")],
    },
    ShippedModel {
        name: "h1",
        aliases: &["unitree_h1"],
        description: "Unitree H1, 19 DoF (no hands: TCP offset from the elbow link)",
        format: ModelFormat::Urdf,
        path: "h1/h1.urdf",
        licence: "BSD-3-Clause",
        licence_text: include_str!("../models/h1/LICENSE"),
        profile: include_str!("../models/h1/profile.toml"),
        files: &[model_file!("h1/h1.urdf")],
    },
    ShippedModel {
        name: "g1_mjcf",
        aliases: &["mujoco_g1"],
        description: "Unitree G1, 29 DoF (rev 1.0), MuJoCo Menagerie MJCF",
        format: ModelFormat::Mjcf,
        path: "g1_mjcf/g1.xml",
        licence: "BSD-3-Clause",
        licence_text: include_str!("../models/g1_mjcf/LICENSE"),
        profile: include_str!("../models/g1_mjcf/profile.toml"),
        files: &[model_file!("g1_mjcf/g1.xml")],
    },
    ShippedModel {
        name: "h1_mjcf",
        aliases: &["mujoco_h1"],
        description: "Unitree H1, 19 DoF, MuJoCo Menagerie MJCF",
        format: ModelFormat::Mjcf,
        path: "h1_mjcf/h1.xml",
        licence: "BSD-3-Clause",
        licence_text: include_str!("../models/h1_mjcf/LICENSE"),
        profile: include_str!("../models/h1_mjcf/profile.toml"),
        files: &[model_file!("h1_mjcf/h1.xml")],
    },
    ShippedModel {
        name: "atlas_v4",
        aliases: &["atlas"],
        description: "Boston Dynamics Atlas v4 with Multisense head, 30 DoF",
        format: ModelFormat::Urdf,
        path: "atlas_v4/atlas_v4_with_multisense.urdf",
        licence: "MIT",
        licence_text: include_str!("../models/atlas_v4/LICENSE"),
        profile: include_str!("../models/atlas_v4/profile.toml"),
        files: &[model_file!("atlas_v4/atlas_v4_with_multisense.urdf")],
    },
    ShippedModel {
        name: "jvrc1",
        aliases: &["jvrc", "jvrc-1"],
        description: "JVRC-1 (AIST), 44 joints of which 10 finger mimics",
        format: ModelFormat::Urdf,
        path: "jvrc1/jvrc1.urdf",
        licence: "Apache-2.0",
        licence_text: include_str!("../models/jvrc1/LICENSE"),
        profile: include_str!("../models/jvrc1/profile.toml"),
        files: &[model_file!("jvrc1/jvrc1.urdf")],
    },
    ShippedModel {
        name: "armar3",
        aliases: &["armar-iii", "armariii", "armar_iii"],
        description: "KIT ARMAR-III (Simox XML, with hands and head)",
        format: ModelFormat::Simox,
        path: "armar3/ArmarIII.xml",
        licence: "LGPL-2.1",
        licence_text: include_str!("../models/armar3/LICENSE"),
        profile: include_str!("../models/armar3/profile.toml"),
        files: &[
            model_file!("armar3/ArmarIII.xml"),
            model_file!("armar3/ArmarIII-Head.xml"),
            model_file!("armar3/ArmarIII-LeftArm.xml"),
            model_file!("armar3/ArmarIII-RightArm.xml"),
            model_file!("armar3/ArmarIII-LeftHand.xml"),
            model_file!("armar3/ArmarIII-RightHand.xml"),
        ],
    },
];

/// The shipped model called `name` (or one of its aliases), case-insensitively.
pub fn shipped(name: &str) -> Option<&'static ShippedModel> {
    SHIPPED.iter().find(|m| {
        m.name.eq_ignore_ascii_case(name) || m.aliases.iter().any(|a| a.eq_ignore_ascii_case(name))
    })
}

/// The shipped model whose main file has the file name of `model_path` (the `Model path` a
/// retargeted robot motion carries, e.g. `robots/models/g1/g1_29dof_rev_1_0.urdf`).
pub fn shipped_by_file_name(model_path: &str) -> Option<&'static ShippedModel> {
    let wanted = Path::new(model_path.rsplit(['/', '\\']).next().unwrap_or(model_path));
    SHIPPED
        .iter()
        .find(|m| Path::new(m.path).file_name() == Some(wanted.as_os_str()))
}

impl ShippedModel {
    /// The URDF text of a URDF model (`None` for Simox models).
    pub fn urdf_text(&self) -> Option<&'static str> {
        if self.format != ModelFormat::Urdf {
            return None;
        }
        self.files
            .iter()
            .find(|(p, _)| *p == self.path)
            .map(|(_, text)| *text)
    }

    /// The text of a model file by its path inside `robots/models/`.
    fn file(&self, path: &Path) -> std::io::Result<String> {
        let wanted = normalise(path);
        self.files
            .iter()
            .find(|(p, _)| Path::new(p) == wanted)
            .map(|(_, text)| (*text).to_owned())
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!(
                        "{} is not a file of the shipped model {}",
                        path.display(),
                        self.name
                    ),
                )
            })
    }

    /// Loads the model.
    pub fn load(&self, mimic: MimicMode) -> Result<Robot, LoadError> {
        let source = RobotSource::Embedded(PathBuf::from(self.path));
        let path = Path::new(self.path);
        match self.format {
            ModelFormat::Urdf => {
                let text = self.file(path).map_err(|source| LoadError::Io {
                    file: self.path.to_owned(),
                    source,
                })?;
                let robot = crate::urdf::load_str_named(&text, self.path, mimic, source)?;
                Ok(robot.renamed(self.name))
            }
            ModelFormat::Simox => {
                let read = |p: &Path| self.file(p);
                let robot = crate::simox::load_with(path, &read, source)?;
                Ok(robot.renamed(self.name))
            }
            ModelFormat::Mjcf => Ok(self.read_mjcf(mimic)?.robot.renamed(self.name)),
        }
    }

    /// The whole MJCF model of an MJCF robot (geoms, sites, qpos layout); `None` for the others.
    pub fn mjcf_model(
        &self,
        mimic: MimicMode,
    ) -> Option<Result<crate::mjcf::MjcfModel, LoadError>> {
        (self.format == ModelFormat::Mjcf).then(|| Ok(self.read_mjcf(mimic)?))
    }

    fn read_mjcf(
        &self,
        mimic: MimicMode,
    ) -> Result<crate::mjcf::MjcfModel, crate::mjcf::MjcfError> {
        let source = RobotSource::Embedded(PathBuf::from(self.path));
        let read = |p: &Path| self.file(p).map(String::into_bytes);
        crate::mjcf::read_with(Path::new(self.path), &read, mimic, source)
    }

    /// The model and its profile, prepared to retarget motions of `human`.
    pub fn retargeter(
        &self,
        human: &crate::retarget::Human,
    ) -> Result<crate::retarget::Retargeter, LoadError> {
        let robot = self.load(MimicMode::Enforce)?;
        let profile = self.load_profile()?;
        Ok(crate::retarget::Retargeter::new(&robot, human, &profile)?)
    }

    /// The parsed retargeting profile.
    pub fn load_profile(&self) -> Result<Profile, LoadError> {
        Profile::from_toml(self.profile, &format!("{}/profile.toml", self.name))
            .map_err(LoadError::Profile)
    }
}

fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_model_by_the_file_name_of_a_model_path() {
        let g1 = shipped_by_file_name("robots/models/g1/g1_29dof_rev_1_0.urdf").expect("g1");
        assert_eq!(g1.name, "g1");
        assert!(g1.urdf_text().is_some_and(|t| t.contains("<robot")));
        let armar = shipped_by_file_name("C:\\data\\ArmarIII.xml").expect("armar3");
        assert!(armar.urdf_text().is_none());
        assert!(shipped_by_file_name("robots/models/g1/other.urdf").is_none());
    }
}

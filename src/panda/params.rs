//! The Panda's kinematic and dynamic parameters, read from `data/panda.toml`
//! (a verbatim copy of the project's shared parameter file; see its header
//! for the sources). Nothing here is retyped by hand.

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

/// The parameter file, embedded at build time.
pub const PANDA_TOML: &str = include_str!("../../data/panda.toml");

/// One revolute joint: the fixed transform from the parent link frame at
/// q = 0 (`Trans(xyz) * Rot(rpy)`, then `Rot(z, q)`), and its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The joint's name in the URDF.
    pub name: String,
    /// Joint origin in the parent frame (m).
    pub origin: Vector3<f64>,
    /// Joint frame rotation in the parent frame.
    pub rotation: Matrix3<f64>,
    /// Lower position limit (rad).
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Velocity limit (rad/s).
    pub velocity: f64,
    /// Torque (effort) limit (N m).
    pub effort: f64,
}

/// A link's inertial: mass, centre of mass and inertia about the centre of
/// mass, both in the link frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkInertia {
    /// Link mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, in the link frame (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// Everything the model needs.
#[derive(Clone, Debug, PartialEq)]
pub struct PandaParams {
    /// The seven joints, base to flange.
    pub joints: [Joint; 7],
    /// Links 1..7 (index 0 is link 1).
    pub links: [LinkInertia; 7],
    /// Flange (panda_link8) in the link-7 frame.
    pub flange_origin: Vector3<f64>,
    /// The flange frame's rotation in the last link's frame.
    pub flange_rotation: Matrix3<f64>,
    /// Gravity in the base frame (m/s^2).
    pub gravity: Vector3<f64>,
    /// The angle joint 7 is locked at in the 6-joint model.
    pub locked_angle: f64,
}

#[derive(Deserialize)]
struct File {
    meta: Meta,
    locked: Locked,
    joints: Vec<JointEntry>,
    flange: FrameEntry,
    links: Vec<LinkEntry>,
    alternative_inertials: Alternative,
}

#[derive(Deserialize)]
struct Meta {
    gravity: [f64; 3],
}

#[derive(Deserialize)]
struct Locked {
    value: f64,
}

#[derive(Deserialize)]
struct JointEntry {
    index: usize,
    name: String,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    lower: f64,
    upper: f64,
    velocity: f64,
    effort: f64,
}

#[derive(Deserialize)]
struct FrameEntry {
    xyz: [f64; 3],
    rpy: [f64; 3],
}

#[derive(Deserialize)]
struct LinkEntry {
    index: usize,
    mass: f64,
    com: [f64; 3],
    ixx: f64,
    ixy: f64,
    ixz: f64,
    iyy: f64,
    iyz: f64,
    izz: f64,
}

#[derive(Deserialize)]
struct Alternative {
    links: Vec<LinkEntry>,
}

/// Which inertial set to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InertialSet {
    /// The identified set of the URDF (Gaz et al. 2019).
    Primary,
    /// `[alternative_inertials]` (franka_description 0.4.0), about 18 % lighter.
    Alternative,
}

/// R = Rz(yaw) Ry(pitch) Rx(roll) (URDF fixed-axis rpy).
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

fn link(e: &LinkEntry) -> LinkInertia {
    LinkInertia {
        mass: e.mass,
        com: Vector3::from(e.com),
        inertia: Matrix3::new(
            e.ixx, e.ixy, e.ixz, e.ixy, e.iyy, e.iyz, e.ixz, e.iyz, e.izz,
        ),
    }
}

/// Why a parameter file was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// Not TOML, or not the format of `data/panda.toml`.
    #[error("panda parameters: {0}")]
    Syntax(String),
    /// The Panda has seven joints.
    #[error("panda parameters: expected 7 joints, found {found}")]
    JointCount {
        /// How many the file has.
        found: usize,
    },
    /// Joints come in order, each about its own +z.
    #[error("panda parameters: joint {name} must be index {index} about +z")]
    Joint {
        /// The joint's name.
        name: String,
        /// The index it must have.
        index: usize,
    },
    /// Every link needs its inertials.
    #[error("panda parameters: link {index} missing")]
    MissingLink {
        /// The missing link's index (1-7).
        index: usize,
    },
}

impl PandaParams {
    /// The embedded parameters with the given inertial set.
    pub fn load(set: InertialSet) -> Result<PandaParams, ParamsError> {
        Self::parse(PANDA_TOML, set)
    }

    /// Parameters from a file's text in the format of `data/panda.toml`.
    pub fn parse(text: &str, set: InertialSet) -> Result<PandaParams, ParamsError> {
        let file: File =
            toml::from_str(text).map_err(|e| ParamsError::Syntax(e.message().to_owned()))?;
        if file.joints.len() != 7 {
            return Err(ParamsError::JointCount {
                found: file.joints.len(),
            });
        }
        let mut joints = Vec::with_capacity(7);
        for (i, j) in file.joints.iter().enumerate() {
            if j.index != i + 1 || j.axis != [0.0, 0.0, 1.0] {
                return Err(ParamsError::Joint {
                    name: j.name.clone(),
                    index: i + 1,
                });
            }
            joints.push(Joint {
                name: j.name.clone(),
                origin: Vector3::from(j.xyz),
                rotation: rpy_matrix(j.rpy),
                lower: j.lower,
                upper: j.upper,
                velocity: j.velocity,
                effort: j.effort,
            });
        }
        let entries = match set {
            InertialSet::Primary => &file.links,
            InertialSet::Alternative => &file.alternative_inertials.links,
        };
        let mut links = Vec::with_capacity(7);
        for i in 1..=7 {
            let e = entries
                .iter()
                .find(|l| l.index == i)
                .ok_or(ParamsError::MissingLink { index: i })?;
            links.push(link(e));
        }
        Ok(PandaParams {
            joints: joints
                .try_into()
                .map_err(|j: Vec<Joint>| ParamsError::JointCount { found: j.len() })?,
            links: links
                .try_into()
                .map_err(|l: Vec<LinkInertia>| ParamsError::MissingLink { index: l.len() + 1 })?,
            flange_origin: Vector3::from(file.flange.xyz),
            flange_rotation: rpy_matrix(file.flange.rpy),
            gravity: Vector3::from(file.meta.gravity),
            locked_angle: file.locked.value,
        })
    }
}

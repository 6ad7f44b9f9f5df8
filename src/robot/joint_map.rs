//! Name-based maps between actuated joints, `qpos`/`qvel` addresses and actuator ids.
//!
//! Built only from the handshake's names. Declaration order never matters: the Go2 declares its actuators
//! FR, FL, RR, RL while its joints (and so `qpos`) run FL, FR, RL, RR.

use std::collections::BTreeMap;
use std::path::Path;

use super::config::JointGains;
use super::error::RobotError;
use super::model_info::ModelInfo;

/// One actuated joint and where its numbers live.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatedJoint {
    /// Joint name.
    pub name: String,
    /// Index in `qpos`.
    pub qpos_adr: usize,
    /// Index in `qvel` (and `qfrc_bias`, Jacobian columns).
    pub dof_adr: usize,
    /// Index in the command arrays (actuator id).
    pub actuator_id: usize,
    /// Joint range [rad] (±∞ if unlimited).
    pub range: [f64; 2],
    /// Torque limits [N·m].
    pub torque_limit: [f64; 2],
}

/// The free joint of the robot's base.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FreeJoint {
    /// Index of x in `qpos` (then y, z, qw, qx, qy, qz).
    pub qpos_adr: usize,
    /// Index of vx in `qvel` (then vy, vz world; wx, wy, wz base frame).
    pub dof_adr: usize,
}

/// All actuated joints, in actuator-id order, with a name index.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMap {
    joints: Vec<ActuatedJoint>,
    by_name: BTreeMap<String, usize>,
}

impl JointMap {
    /// Builds the map from the model's actuators, each resolved to its joint by name.
    pub fn from_model(model: &ModelInfo) -> Result<JointMap, RobotError> {
        let mut actuators: Vec<_> = model.actuators.iter().collect();
        actuators.sort_by_key(|a| a.id);
        let mut joints = Vec::with_capacity(actuators.len());
        let mut by_name = BTreeMap::new();
        for actuator in actuators {
            let joint = model.joint(&actuator.joint)?;
            let range = if joint.limited {
                joint.range
            } else {
                [f64::NEG_INFINITY, f64::INFINITY]
            };
            by_name.insert(joint.name.clone(), joints.len());
            joints.push(ActuatedJoint {
                name: joint.name.clone(),
                qpos_adr: joint.qpos_adr,
                dof_adr: joint.dof_adr,
                actuator_id: actuator.id,
                range,
                torque_limit: actuator.force_range,
            });
        }
        Ok(JointMap { joints, by_name })
    }

    /// Number of actuated joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Joints in map order (index `i` is what controllers call joint `i`).
    pub fn joints(&self) -> &[ActuatedJoint] {
        &self.joints
    }

    /// Map index of a joint name.
    pub fn index(&self, name: &str) -> Result<usize, RobotError> {
        self.by_name
            .get(name)
            .copied()
            .ok_or_else(|| RobotError::MissingInModel {
                kind: "joint",
                name: name.to_string(),
            })
    }

    /// Resolves a name-keyed gain table to one entry per joint, refusing unknown and missing names.
    pub fn gains_by_index(
        &self,
        table: &BTreeMap<String, JointGains>,
        file: &Path,
        key: &str,
    ) -> Result<Vec<JointGains>, RobotError> {
        for name in table.keys() {
            if !self.by_name.contains_key(name) {
                return Err(RobotError::UnknownJoint {
                    path: file.to_path_buf(),
                    key: key.to_string(),
                    joint: name.clone(),
                    known: self.by_name.keys().cloned().collect::<Vec<_>>().join(", "),
                });
            }
        }
        self.joints
            .iter()
            .map(|joint| {
                table
                    .get(&joint.name)
                    .copied()
                    .ok_or_else(|| RobotError::MissingJoint {
                        path: file.to_path_buf(),
                        key: key.to_string(),
                        joint: joint.name.clone(),
                    })
            })
            .collect()
    }
}

impl FreeJoint {
    /// The free joint of `base_body`.
    pub fn of_body(model: &ModelInfo, base_body: &str) -> Result<FreeJoint, RobotError> {
        model
            .joints
            .iter()
            .find(|j| j.kind == "free" && j.body == base_body)
            .map(|j| FreeJoint {
                qpos_adr: j.qpos_adr,
                dof_adr: j.dof_adr,
            })
            .ok_or_else(|| RobotError::MissingInModel {
                kind: "free joint on body",
                name: base_body.to_string(),
            })
    }
}

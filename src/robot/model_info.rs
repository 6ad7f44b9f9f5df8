//! The compiled model as the sim describes it in the handshake: names and addresses, nothing by order.

use serde::Deserialize;

use super::error::RobotError;

/// A joint of the compiled model.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct JointInfo {
    /// Joint name.
    pub name: String,
    /// "free", "ball", "slide" or "hinge".
    #[serde(rename = "type")]
    pub kind: String,
    /// Index of its first value in `qpos`.
    pub qpos_adr: usize,
    /// Index of its first value in `qvel`.
    pub dof_adr: usize,
    /// Body the joint moves.
    pub body: String,
    /// Whether `range` applies.
    pub limited: bool,
    /// Lower and upper limit [rad or m].
    pub range: [f64; 2],
}

/// An actuator of the compiled model.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct ActuatorInfo {
    /// Actuator name.
    pub name: String,
    /// Index in `ctrl` and in the command arrays.
    pub id: usize,
    /// Joint it drives.
    pub joint: String,
    /// Torque limits [N·m].
    pub force_range: [f64; 2],
}

/// A body of the compiled model.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct BodyInfo {
    /// Body name ("world" for id 0).
    pub name: String,
    /// Body id (row of `xpos`/`xquat`).
    pub id: usize,
    /// Parent body id.
    pub parent: usize,
    /// Mass [kg].
    pub mass: f64,
}

/// A site of the compiled model.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct SiteInfo {
    /// Site name.
    pub name: String,
    /// Site id.
    pub id: usize,
    /// Body it is attached to.
    pub body: String,
}

/// A sensor of the compiled model.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct SensorInfo {
    /// Sensor name.
    pub name: String,
    /// MuJoCo sensor type, lower case without prefix ("touch", "gyro", "framequat", …).
    #[serde(rename = "type")]
    pub kind: String,
    /// Index of its first value in `sensordata`.
    pub adr: usize,
    /// Number of values.
    pub dim: usize,
}

/// A keyframe.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct KeyframeInfo {
    /// Keyframe name.
    pub name: String,
    /// Its `qpos`.
    pub qpos: Vec<f64>,
}

/// A camera of the compiled model, fixed in a body.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct CameraInfo {
    /// Camera name.
    pub name: String,
    /// Body it is fixed to.
    pub body: String,
    /// Position in that body [m].
    pub pos: [f64; 3],
    /// Orientation in that body (w, x, y, z); MuJoCo cameras look along their −z with +y up.
    pub quat: [f64; 4],
    /// Vertical field of view [deg] as configured for this run.
    pub fovy_deg: f64,
}

/// Everything the sim publishes about the compiled scene + robot.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct ModelInfo {
    /// MuJoCo version of the sim.
    pub mujoco_version: String,
    /// Physics time step [s].
    pub timestep: f64,
    /// Gravity [m/s²].
    pub gravity: [f64; 3],
    /// Sizes.
    pub nq: usize,
    /// Degrees of freedom.
    pub nv: usize,
    /// Actuators.
    pub nu: usize,
    /// Bodies including the world.
    pub nbody: usize,
    /// Sensor output scalars.
    pub nsensordata: usize,
    /// Mass of everything that moves [kg].
    pub total_mass: f64,
    /// Joints.
    pub joints: Vec<JointInfo>,
    /// Actuators.
    pub actuators: Vec<ActuatorInfo>,
    /// Bodies.
    pub bodies: Vec<BodyInfo>,
    /// Sites.
    pub sites: Vec<SiteInfo>,
    /// Sensors.
    pub sensors: Vec<SensorInfo>,
    /// Keyframes.
    pub keyframes: Vec<KeyframeInfo>,
    /// Body ids whose Jacobians are published, in order.
    pub jacobian_bodies: Vec<usize>,
    /// Cameras.
    #[serde(default)]
    pub cameras: Vec<CameraInfo>,
}

impl ModelInfo {
    /// Parses the handshake text.
    pub fn from_handshake(text: &str) -> Result<ModelInfo, RobotError> {
        serde_json::from_str(text).map_err(|e| RobotError::Handshake(e.to_string()))
    }

    /// A joint by name.
    pub fn joint(&self, name: &str) -> Result<&JointInfo, RobotError> {
        self.joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| RobotError::MissingInModel {
                kind: "joint",
                name: name.to_string(),
            })
    }

    /// A body by name.
    pub fn body(&self, name: &str) -> Result<&BodyInfo, RobotError> {
        self.bodies
            .iter()
            .find(|b| b.name == name)
            .ok_or_else(|| RobotError::MissingInModel {
                kind: "body",
                name: name.to_string(),
            })
    }

    /// A sensor by name, checking its dimension.
    pub fn sensor(&self, name: &str, dim: usize) -> Result<&SensorInfo, RobotError> {
        let sensor = self
            .sensors
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| RobotError::MissingInModel {
                kind: "sensor",
                name: name.to_string(),
            })?;
        if sensor.dim != dim {
            return Err(RobotError::SensorDim {
                name: name.to_string(),
                expected: dim,
                found: sensor.dim,
            });
        }
        Ok(sensor)
    }

    /// A keyframe by name.
    pub fn keyframe(&self, name: &str) -> Result<&KeyframeInfo, RobotError> {
        self.keyframes
            .iter()
            .find(|k| k.name == name)
            .ok_or_else(|| RobotError::MissingInModel {
                kind: "keyframe",
                name: name.to_string(),
            })
    }
}

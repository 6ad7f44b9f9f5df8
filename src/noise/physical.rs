//! The physical parameters of one episode, drawn from [`PhysicalNoiseConfig`] and sent to the sim in the launch
//! request (`python_bridge/gaitgap_sim/noise.py` applies them to the compiled model, by name).

use serde::{Deserialize, Serialize};

use super::config::{NoiseConfigError, PhysicalNoiseConfig};
use crate::rng::Rng;
use crate::robot::RobotConfig;

/// Keep the start free of bumps within this radius [m], so no robot starts standing on one.
const BUMP_CLEAR_RADIUS_M: f64 = 0.6;
/// Bump half side range [m]: small tiles, about a foot's size.
const BUMP_HALF_SIDE_M: (f64, f64) = (0.05, 0.15);

/// What the sim applies to the compiled model before the first step. Field names are the launch request's keys.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalParams {
    /// Sliding friction of the foot bodies' geoms and of every static (world-body) geom; None: unchanged.
    pub friction: Option<f64>,
    /// Bodies whose geoms are the feet (the robot's `feet[].body`).
    pub foot_bodies: Vec<String>,
    /// Point mass added to the base body [kg].
    pub payload_kg: f64,
    /// Where the payload sits relative to the base's centre of mass, base frame x, y [m].
    pub payload_offset_m: [f64; 2],
    /// The base body (carries the free joint).
    pub base_body: String,
    /// Factor on the actuated joints' damping.
    pub damping_scale: f64,
    /// Added friction loss of actuated joints [N·m].
    pub frictionloss_nm: f64,
    /// Added armature of actuated joints [kg·m²].
    pub armature_kgm2: f64,
    /// Factor on every motor's torque limit.
    pub strength: f64,
    /// The joint whose motor is weaker still, with its factor.
    pub weak_joint: Option<(String, f64)>,
    /// Bumps: `[dx, dy, half_side, height]` relative to the start position [m], axis-aligned boxes on the floor.
    pub bumps: Vec<[f64; 4]>,
}

impl PhysicalParams {
    /// Draws the parameters of one episode.
    pub fn sample(
        config: &PhysicalNoiseConfig,
        rng: &mut Rng,
        robot: &RobotConfig,
    ) -> Result<PhysicalParams, NoiseConfigError> {
        // Draw every random number in a fixed order, used or not, so that changing one term leaves the others'
        // draws as they were.
        let friction_u = rng.range(-1.0, 1.0);
        let payload_angle = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
        let weak_pick = rng.unit();
        let mut bump_rng = Rng::from_seed(rng.next_u64());
        let friction = config
            .friction
            .map(|mu| mu * (1.0 + config.friction_spread * friction_u));
        let actuated: Vec<&String> = robot.stand.gains.keys().collect();
        let weak_joint = match config.weak_joint.as_deref() {
            None => None,
            Some("random") => {
                let index = ((weak_pick * actuated.len() as f64) as usize)
                    .min(actuated.len().saturating_sub(1));
                actuated
                    .get(index)
                    .map(|name| ((*name).clone(), config.weak_joint_strength))
            }
            Some(name) => {
                if !actuated.iter().any(|j| j.as_str() == name) {
                    return Err(NoiseConfigError {
                        key: "physical.weak_joint".into(),
                        value: format!("{name:?}"),
                        rule: format!(
                            "not an actuated joint of `{}`; one of: {}, or \"random\"",
                            robot.name,
                            actuated
                                .iter()
                                .map(|s| s.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    });
                }
                Some((name.to_string(), config.weak_joint_strength))
            }
        };
        let mut bumps = Vec::new();
        if config.bump_height_m > 0.0 {
            let side = 2.0 * config.bump_area_half_m;
            let count = (config.bump_density_per_m2 * side * side).round() as usize;
            while bumps.len() < count {
                let dx = bump_rng.range(-config.bump_area_half_m, config.bump_area_half_m);
                let dy = bump_rng.range(-config.bump_area_half_m, config.bump_area_half_m);
                let half = bump_rng.range(BUMP_HALF_SIDE_M.0, BUMP_HALF_SIDE_M.1);
                let height = bump_rng.range(0.5, 1.0) * config.bump_height_m;
                if dx.hypot(dy) > BUMP_CLEAR_RADIUS_M {
                    bumps.push([dx, dy, half, height]);
                }
            }
        }
        Ok(PhysicalParams {
            friction,
            foot_bodies: robot.feet.iter().map(|f| f.body.clone()).collect(),
            payload_kg: config.payload_kg,
            payload_offset_m: [
                config.payload_offset_m * payload_angle.cos(),
                config.payload_offset_m * payload_angle.sin(),
            ],
            base_body: robot.base_body.clone(),
            damping_scale: config.damping_scale,
            frictionloss_nm: config.frictionloss_nm,
            armature_kgm2: config.armature_kgm2,
            strength: config.strength,
            weak_joint,
            bumps,
        })
    }

    /// True when applying these parameters would change nothing.
    pub fn is_nominal(&self) -> bool {
        self.friction.is_none()
            && self.payload_kg == 0.0
            && self.damping_scale == 1.0
            && self.frictionloss_nm == 0.0
            && self.armature_kgm2 == 0.0
            && self.strength == 1.0
            && self.weak_joint.is_none()
            && self.bumps.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paths::ProjectPaths;

    fn go2() -> RobotConfig {
        RobotConfig::load_named(&ProjectPaths::discover().robots_dir(), "go2").unwrap()
    }

    #[test]
    fn sampling_is_reproducible_per_stream() {
        let config = PhysicalNoiseConfig {
            friction: Some(0.5),
            friction_spread: 0.2,
            payload_kg: 2.0,
            payload_offset_m: 0.05,
            weak_joint: Some("random".into()),
            bump_height_m: 0.02,
            ..Default::default()
        };
        let robot = go2();
        let a = PhysicalParams::sample(&config, &mut Rng::for_stream(3, 7), &robot).unwrap();
        let b = PhysicalParams::sample(&config, &mut Rng::for_stream(3, 7), &robot).unwrap();
        let c = PhysicalParams::sample(&config, &mut Rng::for_stream(3, 8), &robot).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mu = a.friction.unwrap();
        assert!((0.4..=0.6).contains(&mu), "{mu}");
        assert!((a.payload_offset_m[0].hypot(a.payload_offset_m[1]) - 0.05).abs() < 1e-12);
        assert_eq!(a.bumps.len(), 128);
        assert!(a
            .bumps
            .iter()
            .all(|b| b[0].hypot(b[1]) > BUMP_CLEAR_RADIUS_M && b[3] <= 0.02));
        assert_eq!(a.foot_bodies, ["FR_foot", "FL_foot", "RR_foot", "RL_foot"]);
        assert!(robot.stand.gains.contains_key(&a.weak_joint.unwrap().0));
    }

    #[test]
    fn unknown_weak_joint_names_the_key_and_the_joints() {
        let config = PhysicalNoiseConfig {
            weak_joint: Some("FR_knee".into()),
            ..Default::default()
        };
        let err = PhysicalParams::sample(&config, &mut Rng::from_seed(0), &go2()).unwrap_err();
        assert_eq!(err.key, "physical.weak_joint");
        assert!(err.rule.contains("FR_calf_joint"), "{err}");
    }

    #[test]
    fn defaults_are_nominal() {
        let p = PhysicalParams::sample(
            &PhysicalNoiseConfig::default(),
            &mut Rng::from_seed(0),
            &go2(),
        )
        .unwrap();
        assert!(p.is_nominal());
    }
}

//! The Go2's four legs, their sides and the names of their joints in the MJCF.

/// Which side of the body a leg is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// +y of the base.
    Left,
    /// −y of the base.
    Right,
}

impl Side {
    /// +1 on the left, −1 on the right: the sign of every lateral offset of the leg.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// A leg, in Unitree's order (FR, FL, RR, RL), which is also the order of `feet[]` in `robots/go2/robot.toml`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leg {
    /// Front right.
    FrontRight,
    /// Front left.
    FrontLeft,
    /// Rear right.
    RearRight,
    /// Rear left.
    RearLeft,
}

impl Leg {
    /// All legs; `Leg::ALL[leg.index()] == leg`.
    pub const ALL: [Leg; 4] = [
        Leg::FrontRight,
        Leg::FrontLeft,
        Leg::RearRight,
        Leg::RearLeft,
    ];

    /// Position in [`Leg::ALL`] (for per-leg arrays).
    pub fn index(self) -> usize {
        match self {
            Leg::FrontRight => 0,
            Leg::FrontLeft => 1,
            Leg::RearRight => 2,
            Leg::RearLeft => 3,
        }
    }

    /// Short name, as in the MJCF and `robot.toml` ("FR", "FL", "RR", "RL").
    pub fn name(self) -> &'static str {
        match self {
            Leg::FrontRight => "FR",
            Leg::FrontLeft => "FL",
            Leg::RearRight => "RR",
            Leg::RearLeft => "RL",
        }
    }

    /// Left or right.
    pub fn side(self) -> Side {
        match self {
            Leg::FrontLeft | Leg::RearLeft => Side::Left,
            Leg::FrontRight | Leg::RearRight => Side::Right,
        }
    }

    /// Whether the leg is at the front.
    pub fn is_front(self) -> bool {
        matches!(self, Leg::FrontRight | Leg::FrontLeft)
    }

    /// MJCF names of the abduction (hip), hip (thigh) and knee (calf) joints, in that order.
    pub fn joint_names(self) -> [&'static str; 3] {
        match self {
            Leg::FrontRight => ["FR_hip_joint", "FR_thigh_joint", "FR_calf_joint"],
            Leg::FrontLeft => ["FL_hip_joint", "FL_thigh_joint", "FL_calf_joint"],
            Leg::RearRight => ["RR_hip_joint", "RR_thigh_joint", "RR_calf_joint"],
            Leg::RearLeft => ["RL_hip_joint", "RL_thigh_joint", "RL_calf_joint"],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_matches_all_and_names_match_sides() {
        for (i, leg) in Leg::ALL.into_iter().enumerate() {
            assert_eq!(leg.index(), i);
            let name = leg.name();
            assert_eq!(name.ends_with('L'), leg.side() == Side::Left, "{name}");
            assert_eq!(name.starts_with('F'), leg.is_front(), "{name}");
            assert!(leg.joint_names().iter().all(|j| j.starts_with(name)));
        }
    }
}

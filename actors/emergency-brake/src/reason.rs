//! Why the core brakes, and when it lets go: the events the shell turns into the
//! `safety/emergency-brake` alarm.

use glide_messages::Point2;

use crate::sweep::Direction;

/// Why braking started.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum BrakeReason {
    /// An obstacle point inside the stopping envelope.
    Obstacle {
        /// The point, fleet ENU.
        point: Point2,
        /// Travel along the steering arc until the footprint would touch it, metres.
        distance_m: f64,
        /// The envelope's length for that motion, metres.
        reach_m: f64,
        /// The speed the envelope was checked at, m/s.
        speed_mps: f64,
        /// The vehicle's measured speed, m/s (signed).
        measured_mps: f64,
        /// Which way the motion that meets it goes.
        direction: Direction,
    },
    /// No LiDAR evidence fresher than the configured age.
    NoEvidence {
        /// Age of the latest evidence, seconds (`None`: none yet).
        age_s: Option<f64>,
    },
    /// No pose fresher than the configured age.
    NoPose {
        /// Age of the latest pose, seconds (`None`: none yet).
        age_s: Option<f64>,
    },
    /// The command is not finite.
    BadCommand,
}

impl std::fmt::Display for BrakeReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let age =
            |age_s: &Option<f64>| age_s.map_or_else(|| "none yet".to_owned(), |a| format!("the latest {a:.2} s old"));
        match self {
            BrakeReason::Obstacle { point, distance_m, reach_m, speed_mps, measured_mps, direction } => {
                let way = match direction {
                    Direction::Forward => "ahead",
                    Direction::Reverse => "behind",
                };
                write!(
                    f,
                    "obstacle {distance_m:.2} m {way} along the steering arc at ({:.1}, {:.1}), inside the \
                     {reach_m:.2} m stopping envelope of {speed_mps:.2} m/s (measured {measured_mps:.2} m/s)",
                    point.x, point.y
                )
            }
            BrakeReason::NoEvidence { age_s } => write!(f, "no fresh LiDAR evidence ({})", age(age_s)),
            BrakeReason::NoPose { age_s } => write!(f, "no fresh pose ({})", age(age_s)),
            BrakeReason::BadCommand => f.write_str("a command that is not finite"),
        }
    }
}

/// Braking let go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Release {
    /// What started it.
    pub reason: BrakeReason,
    /// How long it braked, seconds.
    pub braked_s: f64,
}

impl std::fmt::Display for Release {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "released after {:.1} s of braking for: {}", self.braked_s, self.reason)
    }
}

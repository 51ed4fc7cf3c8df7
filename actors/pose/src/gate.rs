//! The pose-quality gate: autonomous motion only on a good, fresh pose.
//!
//! [`PoseGate::step`] takes the fix that arrived since the last step (if any) and the time,
//! and says [`Motion::Allowed`] or [`Motion::Hold`] with the reason. The quality test is
//! `quality ≥ min_fix`, or alternatively a known position sigma ≤ `max_position_sigma_m`
//! (for localisers that report an error rather than an RTK state); an invalid fix never
//! passes. The pose must be younger than `max_age_s` and its heading younger than
//! `max_heading_age_s`. After any hold, motion is allowed again only once every test has
//! passed without a break for `recover_s` — a fix flickering between float and fixed does
//! not start and stop the cart.

use std::fmt;

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::fix::PoseFix;
use crate::quality::FixQuality;

/// The gate's settings (`[pose_source.gate]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GateConfig {
    /// The worst fix quality that allows motion.
    pub min_fix: FixQuality,
    /// Alternatively, a position sigma (1σ, metres) at or below this allows motion whatever
    /// the quality (other than invalid); unset, only `min_fix` counts.
    pub max_position_sigma_m: Option<f64>,
    /// The pose must be younger than this, seconds.
    pub max_age_s: f64,
    /// The heading must be younger than this, seconds.
    pub max_heading_age_s: f64,
    /// After a hold, the pose must pass every test this long before motion resumes, seconds.
    pub recover_s: f64,
}

impl Default for GateConfig {
    fn default() -> Self {
        Self {
            min_fix: FixQuality::RtkFixed,
            max_position_sigma_m: None,
            max_age_s: 0.5,
            max_heading_age_s: 1.0,
            recover_s: 2.0,
        }
    }
}

impl Validate for GateConfig {
    fn validate(&self, v: &mut Validator) {
        v.check(
            "min_fix",
            self.min_fix != FixQuality::Invalid,
            "\"invalid\" would allow motion without a position fix",
        );
        if let Some(s) = self.max_position_sigma_m {
            v.range("max_position_sigma_m", s, 0.001, 100.0);
        }
        v.range("max_age_s", self.max_age_s, 0.01, 10.0);
        v.range("max_heading_age_s", self.max_heading_age_s, 0.01, 30.0);
        v.range("recover_s", self.recover_s, 0.0, 600.0);
    }
}

/// Seconds (validated, non-negative) in whole microseconds.
pub(crate) fn us(s: f64) -> u64 {
    (s.max(0.0) * 1e6).round() as u64
}

/// Why the vehicle must hold. `Display` is a sentence for the operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HoldReason {
    /// No fix has arrived yet.
    NoPose,
    /// The fix is invalid: the receiver has no position.
    NoFix,
    /// The fix quality is below `min_fix` (and no sigma passes instead).
    FixBelowMinimum {
        /// The fix's quality.
        quality: FixQuality,
        /// The configured minimum.
        min: FixQuality,
    },
    /// Only the sigma test is configured to pass a fix of this quality, and the sigma is
    /// too large.
    SigmaTooLarge {
        /// The fix's sigma, metres.
        sigma_m: f64,
        /// The configured maximum, metres.
        max_m: f64,
    },
    /// The newest fix is too old.
    Stale {
        /// Its age, seconds.
        age_s: f64,
        /// The configured maximum, seconds.
        max_s: f64,
    },
    /// The heading is too old, or there has never been one (`age_s` is `None`).
    NoHeading {
        /// Its age, seconds.
        age_s: Option<f64>,
    },
    /// The pose holds a non-finite number.
    NotFinite,
    /// Every test passes, but not yet for `recover_s`.
    Recovering {
        /// How long the tests have passed, seconds.
        good_s: f64,
        /// How long they must, seconds.
        need_s: f64,
    },
}

impl fmt::Display for HoldReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            HoldReason::NoPose => write!(f, "no pose fix received yet"),
            HoldReason::NoFix => write!(f, "pose receiver has no position fix"),
            HoldReason::FixBelowMinimum { quality, min } => {
                write!(f, "pose fix dropped to {quality} ({min} required)")
            }
            HoldReason::SigmaTooLarge { sigma_m, max_m } => {
                write!(f, "pose position error is {sigma_m:.2} m (max {max_m:.2} m)")
            }
            HoldReason::Stale { age_s, max_s } => write!(f, "pose is {age_s:.1} s old (max {max_s:.1} s)"),
            HoldReason::NoHeading { age_s: Some(a) } => write!(f, "no heading for {a:.1} s"),
            HoldReason::NoHeading { age_s: None } => write!(f, "no heading received yet"),
            HoldReason::NotFinite => write!(f, "pose is not a finite number"),
            HoldReason::Recovering { good_s, need_s } => {
                write!(f, "pose quality recovering ({good_s:.1} s of {need_s:.1} s good)")
            }
        }
    }
}

/// The gate's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Autonomous motion may go on.
    Allowed,
    /// Brake and hold, for this reason.
    Hold(HoldReason),
}

impl Motion {
    /// Whether motion is allowed.
    pub fn is_allowed(&self) -> bool {
        matches!(self, Motion::Allowed)
    }
}

/// The gate's state: the newest fix and since when every test has passed.
#[derive(Debug, Clone)]
pub struct PoseGate {
    cfg: GateConfig,
    latest: Option<PoseFix>,
    good_since_us: Option<u64>,
}

impl PoseGate {
    /// A gate that holds until a good pose has lasted `recover_s`.
    pub fn new(cfg: GateConfig) -> Self {
        Self { cfg, latest: None, good_since_us: None }
    }

    /// The settings.
    pub fn config(&self) -> &GateConfig {
        &self.cfg
    }

    /// The newest fix seen.
    pub fn latest(&self) -> Option<&PoseFix> {
        self.latest.as_ref()
    }

    /// One step: `fix` is the fix that arrived since the previous step, if any (pass every
    /// fix, so that a short drop between steps still restarts the recovery); `now_us` the
    /// host's monotonic time.
    pub fn step(&mut self, fix: Option<&PoseFix>, now_us: u64) -> Motion {
        if let Some(f) = fix {
            // A fix whose own quality fails restarts the recovery even if a later one passes.
            if self.quality_problem(f).is_some() {
                self.good_since_us = None;
            }
            let newer = self.latest.is_none_or(|l| f.time_us >= l.time_us);
            if newer {
                self.latest = Some(*f);
            }
        }
        match self.problem(now_us) {
            Some(reason) => {
                self.good_since_us = None;
                Motion::Hold(reason)
            }
            None => {
                let since = *self.good_since_us.get_or_insert(now_us);
                let good = now_us.saturating_sub(since);
                let need = us(self.cfg.recover_s);
                if good >= need {
                    Motion::Allowed
                } else {
                    Motion::Hold(HoldReason::Recovering { good_s: good as f64 * 1e-6, need_s: self.cfg.recover_s })
                }
            }
        }
    }

    /// What is wrong with the newest fix at `now_us`, if anything.
    fn problem(&self, now_us: u64) -> Option<HoldReason> {
        let Some(f) = self.latest.as_ref() else {
            return Some(HoldReason::NoPose);
        };
        // A fix stamped after `now_us` (clock skew of an external publisher) counts as fresh
        // only up to the same bound: it cannot make a stream look fresher than it is.
        let age_us = now_us.abs_diff(f.time_us);
        if age_us > us(self.cfg.max_age_s) {
            return Some(HoldReason::Stale { age_s: age_us as f64 * 1e-6, max_s: self.cfg.max_age_s });
        }
        // After staleness: when the stream has stopped, that is what the operator must read.
        if let Some(q) = self.quality_problem(f) {
            return Some(q);
        }
        match f.heading_time_us {
            None => return Some(HoldReason::NoHeading { age_s: None }),
            Some(t) => {
                let age = now_us.abs_diff(t);
                if age > us(self.cfg.max_heading_age_s) {
                    return Some(HoldReason::NoHeading { age_s: Some(age as f64 * 1e-6) });
                }
            }
        }
        None
    }

    /// What is wrong with a fix's own quality, if anything.
    fn quality_problem(&self, f: &PoseFix) -> Option<HoldReason> {
        if !(f.pose.is_finite() && f.z_m.is_finite()) {
            return Some(HoldReason::NotFinite);
        }
        if f.quality == FixQuality::Invalid {
            return Some(HoldReason::NoFix);
        }
        if f.quality >= self.cfg.min_fix {
            return None;
        }
        match (self.cfg.max_position_sigma_m, f.position_sigma_m) {
            (Some(max), Some(s)) if s.is_finite() && s <= max => None,
            // The sigma test is the one that could have passed it: say so when the quality
            // would never have been enough on its own anyway.
            (Some(max), Some(s)) if s.is_finite() => Some(HoldReason::SigmaTooLarge { sigma_m: s, max_m: max }),
            _ => Some(HoldReason::FixBelowMinimum { quality: f.quality, min: self.cfg.min_fix }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fix::HeadingOrigin;
    use glide_messages::Pose2;

    fn fix(quality: FixQuality, t: u64) -> PoseFix {
        PoseFix {
            pose: Pose2::new(1.0, 2.0, 0.3),
            z_m: 0.0,
            speed_mps: Some(1.0),
            quality,
            position_sigma_m: None,
            time_us: t,
            heading_time_us: Some(t),
            heading_origin: HeadingOrigin::TrueHeading,
        }
    }

    #[test]
    fn reasons_read_as_sentences() {
        let r = HoldReason::FixBelowMinimum { quality: FixQuality::Single, min: FixQuality::RtkFixed };
        assert_eq!(r.to_string(), "pose fix dropped to single (RTK fixed required)");
        assert_eq!(HoldReason::Stale { age_s: 0.8, max_s: 0.5 }.to_string(), "pose is 0.8 s old (max 0.5 s)");
        assert_eq!(HoldReason::NoHeading { age_s: Some(2.1) }.to_string(), "no heading for 2.1 s");
    }

    #[test]
    fn it_holds_until_recovered_then_allows_then_holds_on_a_drop() {
        let mut g = PoseGate::new(GateConfig { recover_s: 1.0, ..GateConfig::default() });
        assert_eq!(g.step(None, 0), Motion::Hold(HoldReason::NoPose));
        let mut t = 0;
        let mut allowed_at = None;
        while t <= 1_500_000 {
            if g.step(Some(&fix(FixQuality::RtkFixed, t)), t).is_allowed() && allowed_at.is_none() {
                allowed_at = Some(t);
            }
            t += 100_000;
        }
        assert_eq!(allowed_at, Some(1_000_000));
        let m = g.step(Some(&fix(FixQuality::Single, t)), t);
        assert_eq!(
            m,
            Motion::Hold(HoldReason::FixBelowMinimum { quality: FixQuality::Single, min: FixQuality::RtkFixed })
        );
        // Stale: no fix for 0.6 s.
        let mut g = PoseGate::new(GateConfig { recover_s: 0.0, ..GateConfig::default() });
        assert!(g.step(Some(&fix(FixQuality::RtkFixed, 0)), 0).is_allowed());
        assert!(matches!(g.step(None, 600_000), Motion::Hold(HoldReason::Stale { .. })));
    }

    #[test]
    fn a_small_sigma_passes_a_lower_quality() {
        let cfg = GateConfig { max_position_sigma_m: Some(0.1), recover_s: 0.0, ..GateConfig::default() };
        let mut g = PoseGate::new(cfg);
        let mut f = fix(FixQuality::DeadReckoning, 0);
        f.position_sigma_m = Some(0.05);
        assert!(g.step(Some(&f), 0).is_allowed());
        f.position_sigma_m = Some(0.5);
        assert_eq!(g.step(Some(&f), 0), Motion::Hold(HoldReason::SigmaTooLarge { sigma_m: 0.5, max_m: 0.1 }));
        f.quality = FixQuality::Invalid;
        f.position_sigma_m = Some(0.01);
        assert_eq!(g.step(Some(&f), 0), Motion::Hold(HoldReason::NoFix));
    }

    #[test]
    fn a_short_drop_between_steps_restarts_recovery() {
        let mut g = PoseGate::new(GateConfig { recover_s: 1.0, ..GateConfig::default() });
        for t in (0..=1_000_000).step_by(100_000) {
            g.step(Some(&fix(FixQuality::RtkFixed, t)), t);
        }
        assert!(g.step(None, 1_000_000).is_allowed());
        // A single fix drops to float, the next is fixed again before the gate is stepped
        // for the time.
        g.step(Some(&fix(FixQuality::RtkFloat, 1_100_000)), 1_100_000);
        assert!(!g.step(Some(&fix(FixQuality::RtkFixed, 1_200_000)), 1_200_000).is_allowed());
    }
}

//! Comparing recorded outputs with replayed ones across targets. A recording made on another
//! target (an aarch64 vehicle's, replayed on an x86 laptop) need not replay bit for bit: the
//! platforms' libm (`sin`, `atan2`, `exp`, …) may round differently in the last place, and
//! a core's state carries that forward. Across targets every floating-point number may then
//! differ by the [`Tolerance`]; everything else (integers, enum variants, lengths, strings,
//! the grid's cell codes) must still be the same, so a decision that went the other way is
//! still a divergence.

use serde::Serialize;
use serde_json::Value;

/// Two floating-point numbers are the same when |a − b| ≤ `abs` + `rel` · max(|a|, |b|).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tolerance {
    /// Absolute: metres, radians, seconds or m/s, as the field is.
    pub(crate) abs: f64,
    /// Relative to the larger magnitude.
    pub(crate) rel: f64,
}

impl Tolerance {
    /// Across targets: 1e-6 absolute (a micrometre, a microradian), 1e-9 relative. Last-place
    /// differences of libm are about 1e-16 relative; this leaves room for a core's state to
    /// carry them through a mission, and is far below anything a decision turns on.
    pub(crate) const CROSS_TARGET: Self = Self { abs: 1e-6, rel: 1e-9 };

    /// Whether `a` and `b` are the same within the tolerance, compared field by field.
    pub(crate) fn same<T: Serialize + ?Sized>(&self, a: &T, b: &T) -> Result<bool, String> {
        let a = serde_json::to_value(a).map_err(|e| e.to_string())?;
        let b = serde_json::to_value(b).map_err(|e| e.to_string())?;
        Ok(self.values(&a, &b))
    }

    fn values(&self, a: &Value, b: &Value) -> bool {
        match (a, b) {
            (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
                let (Some(x), Some(y)) = (x.as_f64(), y.as_f64()) else { return false };
                (x - y).abs() <= self.abs + self.rel * x.abs().max(y.abs())
            }
            (Value::Array(x), Value::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(x, y)| self.values(x, y)),
            (Value::Object(x), Value::Object(y)) => {
                x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| self.values(v, w)))
            }
            _ => a == b,
        }
    }
}

#[cfg(test)]
mod tests {
    use glide_messages::local::{Plan, PlanStatus};
    use glide_messages::{Point2, Pose2};
    use glide_roles::ugv::UgvOutput;

    use super::*;

    fn plan(x: f64, seq: u64, status: PlanStatus) -> Vec<UgvOutput> {
        let poses = vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(x, 2.0, 0.5)];
        let goal = Point2::new(x, 2.0);
        vec![UgvOutput::Plan(Plan { seq, stamp_us: 7, target: goal, goal, status, poses })]
    }

    #[test]
    fn numbers_may_differ_within_the_tolerance_and_nothing_else_may() {
        let t = Tolerance::CROSS_TARGET;
        let a = plan(10.0, 3, PlanStatus::ReachesGoal);
        // A last-place difference, as another libm gives.
        assert!(t.same(&a, &plan(10.0 + 4.0 * f64::EPSILON * 10.0, 3, PlanStatus::ReachesGoal)).unwrap());
        assert!(t.same(&a, &plan(10.0 + 5e-7, 3, PlanStatus::ReachesGoal)).unwrap());
        // A real difference in a number, in a count, in a decision.
        assert!(!t.same(&a, &plan(10.001, 3, PlanStatus::ReachesGoal)).unwrap());
        assert!(!t.same(&a, &plan(10.0, 4, PlanStatus::ReachesGoal)).unwrap());
        assert!(!t.same(&a, &plan(10.0, 3, PlanStatus::NoPath)).unwrap());
        let mut longer = plan(10.0, 3, PlanStatus::ReachesGoal);
        if let UgvOutput::Plan(p) = &mut longer[0] {
            p.poses.push(Pose2::new(11.0, 2.0, 0.5));
        }
        assert!(!t.same(&a, &longer).unwrap());
        assert!(!t.same(&a, &Vec::new()).unwrap());
        // Large magnitudes: relative.
        assert!(t.same(&[1e6_f64], &[1e6 + 1e-4]).unwrap());
        assert!(!t.same(&[1e6_f64], &[1e6 + 1e-2]).unwrap());
        // Integers are exact, whatever their size.
        assert!(!t.same(&[1_000_000_000_000_u64], &[1_000_000_000_001_u64]).unwrap());
    }
}

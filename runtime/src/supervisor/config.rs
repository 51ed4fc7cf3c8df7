//! The `[supervisor]` section of a vehicle's config: the root's strategy, the default
//! policy of every child, per-child overrides, and where the control socket lives.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::restart::{Backoff, RestartIntensity, RestartType, Strategy};
use super::spec::{ChildSpec, SupervisorSpec};
use crate::config::{Validate, Validator};

/// Policy overrides for one child, by name (`[supervisor.children.drive-by-wire]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChildPolicy {
    /// Restart type (default: the actor's own).
    pub restart: Option<RestartType>,
    /// Restarts allowed within `period_s`.
    pub max_restarts: Option<u32>,
    /// The intensity window, seconds.
    pub period_s: Option<f64>,
    /// First restart delay, milliseconds (0: restart at once, every time).
    pub backoff_initial_ms: Option<u64>,
    /// Longest restart delay, milliseconds.
    pub backoff_max_ms: Option<u64>,
    /// Graceful-stop timeout, seconds.
    pub shutdown_timeout_s: Option<f64>,
    /// Where the actor's core runs (default: in the supervisor's process). Only actors
    /// that support it may be isolated (the vehicle's config validation says which).
    pub isolation: Option<Isolation>,
}

/// Where a child's core runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Isolation {
    /// In the supervisor's process (the default).
    #[default]
    InProcess,
    /// In a child process of the supervisor (the same binary), restarted when it exits or
    /// is killed; reached over iceoryx2.
    Process,
}

/// `[supervisor]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorConfig {
    /// The root's strategy.
    pub strategy: Strategy,
    /// Default restarts allowed per child within `period_s` (OTP: 1).
    pub max_restarts: u32,
    /// Default intensity window, seconds (OTP: 5).
    pub period_s: f64,
    /// Default first restart delay, milliseconds.
    pub backoff_initial_ms: u64,
    /// Default longest restart delay, milliseconds.
    pub backoff_max_ms: u64,
    /// Default graceful-stop timeout per child, seconds.
    pub shutdown_timeout_s: f64,
    /// Messages a handle buffers while its actor restarts.
    pub restart_buffer: usize,
    /// Where the control socket goes (default: `$XDG_RUNTIME_DIR/glide`, `/run/glide`, or
    /// a per-user temp directory).
    pub runtime_dir: Option<PathBuf>,
    /// Per-child overrides by child name.
    pub children: BTreeMap<String, ChildPolicy>,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        Self {
            strategy: Strategy::OneForOne,
            max_restarts: 1,
            period_s: 5.0,
            backoff_initial_ms: 100,
            backoff_max_ms: 5000,
            shutdown_timeout_s: 5.0,
            restart_buffer: 1024,
            runtime_dir: None,
            children: BTreeMap::new(),
        }
    }
}

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s.max(0.0))
}

impl SupervisorConfig {
    /// The root supervisor's spec with these defaults (no children yet).
    pub fn root_spec(&self) -> SupervisorSpec {
        SupervisorSpec::new(self.strategy)
            .with_intensity(RestartIntensity { max_restarts: self.max_restarts, period: secs(self.period_s) })
            .with_backoff(Backoff::exponential(
                Duration::from_millis(self.backoff_initial_ms),
                Duration::from_millis(self.backoff_max_ms),
            ))
            .with_shutdown_timeout(secs(self.shutdown_timeout_s))
            .with_buffer(self.restart_buffer)
    }

    /// Where child `name`'s core runs.
    pub fn isolation_of(&self, name: &str) -> Isolation {
        self.children.get(name).and_then(|p| p.isolation).unwrap_or_default()
    }

    /// Apply the overrides configured for `child` (by its name); the rest stays as the
    /// actor crate declared it.
    pub fn apply(&self, mut child: ChildSpec) -> ChildSpec {
        let Some(p) = self.children.get(child.name()) else { return child };
        if let Some(r) = p.restart {
            child.restart = r;
        }
        if p.max_restarts.is_some() || p.period_s.is_some() {
            let base = child
                .intensity
                .unwrap_or(RestartIntensity { max_restarts: self.max_restarts, period: secs(self.period_s) });
            child = child.with_intensity(RestartIntensity {
                max_restarts: p.max_restarts.unwrap_or(base.max_restarts),
                period: p.period_s.map(secs).unwrap_or(base.period),
            });
        }
        if p.backoff_initial_ms.is_some() || p.backoff_max_ms.is_some() {
            let initial = p.backoff_initial_ms.unwrap_or(self.backoff_initial_ms);
            let max = p.backoff_max_ms.unwrap_or(self.backoff_max_ms.max(initial));
            child = child.with_backoff(if initial == 0 {
                Backoff::NONE
            } else {
                Backoff::exponential(Duration::from_millis(initial), Duration::from_millis(max))
            });
        }
        if let Some(t) = p.shutdown_timeout_s {
            child = child.with_shutdown_timeout(secs(t));
        }
        child
    }
}

impl Validate for ChildPolicy {
    fn validate(&self, v: &mut Validator) {
        if let Some(p) = self.period_s {
            v.positive("period_s", p);
        }
        if let Some(m) = self.max_restarts {
            v.check("max_restarts", m <= 1000, format!("{m} is out of range: expected 0 ..= 1000"));
        }
        if let (Some(a), Some(b)) = (self.backoff_initial_ms, self.backoff_max_ms) {
            v.check("backoff_max_ms", b >= a, "must be at least backoff_initial_ms");
        }
        if let Some(t) = self.shutdown_timeout_s {
            v.range("shutdown_timeout_s", t, 0.001, 600.0);
        }
    }
}

impl Validate for SupervisorConfig {
    fn validate(&self, v: &mut Validator) {
        v.check(
            "max_restarts",
            self.max_restarts <= 1000,
            format!("{} is out of range: expected 0 ..= 1000", self.max_restarts),
        );
        v.range("period_s", self.period_s, 0.001, 86_400.0);
        v.check(
            "backoff_max_ms",
            self.backoff_max_ms >= self.backoff_initial_ms,
            "must be at least backoff_initial_ms",
        );
        v.range("shutdown_timeout_s", self.shutdown_timeout_s, 0.001, 600.0);
        v.check("restart_buffer", (1..=1_000_000).contains(&self.restart_buffer), "must be 1 ..= 1000000");
        if let Some(dir) = &self.runtime_dir {
            v.check("runtime_dir", dir.is_absolute(), "must be an absolute path");
            // sun_path holds 108 bytes; leave room for `<fleet>.<vehicle>.sock`.
            v.check("runtime_dir", dir.as_os_str().len() <= 60, "must be at most 60 bytes (Unix socket path limit)");
        }
        for (name, p) in &self.children {
            v.section(&format!("children.{name}"), p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_otp() {
        let c = SupervisorConfig::default();
        let spec = c.root_spec();
        assert_eq!(spec.intensity, RestartIntensity::default());
        assert_eq!(spec.strategy, Strategy::OneForOne);
        let mut v = Validator::new();
        c.validate(&mut v);
        assert!(v.into_problems().is_empty());
    }

    #[test]
    fn zero_backoff_override_means_none() {
        let mut c = SupervisorConfig::default();
        c.children.insert(
            "dbw".into(),
            ChildPolicy { backoff_initial_ms: Some(0), max_restarts: Some(5), ..ChildPolicy::default() },
        );
        let child = ChildSpec::new("dbw", RestartType::Permanent, |_ctx| {
            Err::<(crate::supervisor::spec::tests_support::Nop, ()), _>(crate::supervisor::StartError::Factory(
                "x".into(),
            ))
        });
        let child = c.apply(child);
        assert_eq!(child.backoff, Some(Backoff::NONE));
        assert_eq!(child.intensity.map(|i| i.max_restarts), Some(5));
    }

    #[test]
    fn bad_values_are_reported_with_their_keys() {
        let mut c = SupervisorConfig {
            period_s: 0.0,
            backoff_initial_ms: 10,
            backoff_max_ms: 5,
            ..SupervisorConfig::default()
        };
        c.children.insert("x".into(), ChildPolicy { period_s: Some(-1.0), ..ChildPolicy::default() });
        let mut v = Validator::new();
        c.validate(&mut v);
        let keys: Vec<String> = v.into_problems().into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["period_s", "backoff_max_ms", "children.x.period_s"]);
    }
}

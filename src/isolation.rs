//! Process isolation of the actors that support it (`[supervisor.children.<name>]
//! isolation = "process"`): how the supervisor starts each one's child process, and what
//! that process hosts. Both sides derive the channel's sizes from the same config file, so
//! their iceoryx2 services match.

use glide_runtime::isolation::{ChildCommand, IsolatedActor, IsolationConfig, ProcessChildArgs, CHILD_SUBCOMMAND};
use glide_runtime::supervisor::Isolation;

use crate::config::VehicleConfig;

/// Why an isolated child cannot be declared.
#[derive(Debug, thiserror::Error)]
pub(crate) enum IsolationError {
    /// The config was not loaded from a file the child could load too.
    #[error("`{0}` is isolated, but the config was not loaded from a file the child process can read")]
    NoConfigFile(String),
    /// This executable's path is unknown.
    #[error("locating this executable for `{child}`: {source}")]
    Exe {
        /// The child.
        child: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

/// The channel of child `name`: the `[isolation]` section, with room for the largest
/// message the hosted actor exchanges (the planner's: a whole planning window).
pub(crate) fn channel(cfg: &VehicleConfig, name: &str) -> IsolationConfig {
    let mut c = cfg.isolation.clone();
    if name == glide_planner::isolated::CHILD_NAME {
        let window = cfg.mapping.window_width_cells as usize * cfg.mapping.window_height_cells as usize;
        c.max_message_bytes = c.max_message_bytes.max(window + glide_planner::isolated::MESSAGE_MARGIN_BYTES);
    }
    c
}

/// How to start child `name`, when the config isolates it (the detector always runs in
/// its own process): this executable, with the hidden subcommand, the log settings of this
/// process, the same config file and the same `--set` settings.
pub(crate) fn process_args(cfg: &VehicleConfig, name: &str) -> Result<Option<ProcessChildArgs>, IsolationError> {
    let always = name == glide_detection::host::CHILD_NAME;
    if !always && cfg.supervisor.isolation_of(name) != Isolation::Process {
        return Ok(None);
    }
    let config = cfg.source.clone().ok_or_else(|| IsolationError::NoConfigFile(name.to_string()))?;
    let program = std::env::current_exe().map_err(|source| IsolationError::Exe { child: name.to_string(), source })?;
    let mut args: Vec<std::ffi::OsString> = crate::log_args().into_iter().map(Into::into).collect();
    args.extend([CHILD_SUBCOMMAND.into(), "--child".into(), name.into(), "--config".into(), config.into()]);
    args.extend(cfg.overrides.iter().flat_map(|s| ["--set".into(), s.into()]));
    let command = ChildCommand { program, args, env: Vec::new() };
    Ok(Some(ProcessChildArgs {
        name: name.to_string(),
        prefix: cfg.shm.prefix.clone(),
        command,
        config: channel(cfg, name),
    }))
}

/// What the child process for `name` hosts (`None`: the actor cannot be isolated).
pub(crate) fn host(cfg: &VehicleConfig, name: &str) -> Option<Box<dyn IsolatedActor>> {
    match name {
        glide_planner::isolated::CHILD_NAME => {
            Some(Box::new(glide_planner::isolated::PlannerHost::new(cfg.planner.clone(), &cfg.ugv)))
        }
        glide_detection::host::CHILD_NAME if cfg.detection.enabled => {
            Some(Box::new(glide_detection::host::DetectorHost::new(
                cfg.detection.clone(),
                cfg.detection.classes.clone(),
                cfg.shm.clone(),
            )))
        }
        _ => None,
    }
}

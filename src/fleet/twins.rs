//! The UAVs' simulated hardware in the launcher: for each UAV, a supervised tree of its
//! simulated PX4 (MAVLink over UDP to the vehicle's `autopilot.connection`, flying the
//! multirotor model) and its rendered camera (into the vehicle's iceoryx2 camera service),
//! both from the vehicle's own config. The vehicle process reaches them exactly as it
//! reaches PX4 SITL and a camera driver, so killing it leaves the aircraft flying: PX4 keeps
//! its mission, or, in OFFBOARD, takes its offboard-loss failsafe once the setpoints have
//! stopped for COM_OF_LOSS_T (COM_OBL_RC_ACT: by default Position mode, holding where it is)
//! until the restarted companion streams setpoints and asks for OFFBOARD again.

use std::sync::Arc;

use glide_autopilot::sim::GnssNoise;
use glide_runtime::supervisor::{Hardware, OperatorReset, SafeState, SupervisionTree, SupervisorSpec, TreeError};
use glide_sim::camera::TruePose;
use glide_sim_live::AirframeTap;

use crate::config::VehicleConfig;
use crate::fleet::plan::VehiclePlan;

/// One UAV's twin: its tree and where its airframe truly is.
pub(crate) struct Twin {
    /// The vehicle it stands in for.
    pub(crate) name: String,
    /// `px4-sim` and `camera-sim`.
    pub(crate) tree: Arc<SupervisionTree>,
    /// The airframe's true pose, written at every model step.
    pub(crate) tap: AirframeTap,
}

impl Twin {
    /// Where the airframe is now (`None` before its first step).
    pub(crate) fn pose(&self) -> Option<TruePose> {
        *self.tap.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Why a twin cannot be built.
#[derive(Debug, thiserror::Error)]
pub(crate) enum TwinError {
    /// The camera's calibration or the world.
    #[error("{0}: {1}")]
    Uav(String, crate::uav::UavError),
    /// The tree refused the spec.
    #[error("{0}: {1}")]
    Tree(String, TreeError),
}

/// A twin's tree has nothing to hold: the simulated aircraft flies on its own.
pub(crate) struct NoSafeState;

impl SafeState for NoSafeState {
    fn name(&self) -> &str {
        "none"
    }

    fn hold(&self, reset: &OperatorReset) {
        reset.wait();
    }
}

/// The twin of the UAV `plan` describes, configured by `cfg` (its config with the run's
/// settings), hovering at its altitude over its start, its GNSS erring by `gnss_sigma_m`
/// (horizontal, 1σ per axis).
pub(crate) fn build(plan: &VehiclePlan, cfg: &VehicleConfig, gnss_sigma_m: f64) -> Result<Twin, TwinError> {
    let tap = glide_sim_live::airframe_tap();
    let system_id = cfg.autopilot.target_system_id.max(1);
    // Each receiver errs on its own (seeded by the vehicle), vertically half again as much.
    let gnss = GnssNoise {
        sigma_m: gnss_sigma_m,
        vertical_sigma_m: 1.5 * gnss_sigma_m,
        seed: u64::from(system_id),
        ..GnssNoise::default()
    };
    let px4 = glide_sim_live::px4_child(
        cfg.autopilot.connection.clone(),
        cfg.fleet.datum,
        (plan.start, plan.altitude_m),
        system_id,
        (gnss, cfg.live.battery.clone()),
        Some(tap.clone()),
    );
    let camera =
        crate::uav::rendered_camera_child(cfg, tap.clone()).map_err(|e| TwinError::Uav(plan.name.clone(), e))?;
    let spec = SupervisorSpec::new(glide_runtime::supervisor::Strategy::OneForOne).child(px4).child(camera);
    let name = format!("{}-twin", plan.name);
    let tree = SupervisionTree::new(&name, spec, Arc::new(NoSafeState), Hardware::Simulated)
        .map_err(|e| TwinError::Tree(plan.name.clone(), e))?;
    Ok(Twin { name: plan.name.clone(), tree: Arc::new(tree), tap })
}

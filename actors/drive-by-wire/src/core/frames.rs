//! Turning one period's actuation into PACMOD frames, in the order they go on the bus.

use glide_params::UgvParams;

use crate::codec::{
    CommandFlags, FirmwareSupport, Gear, GlobalCmd, GlobalRpt2, PacmodFrame, Pedal, PedalCmd, RollingCounter,
    SafetyBrakeCmd, ShiftCmd, SteeringCmd, SupervisoryCtrl, TurnCmd, TurnSignal,
};
use crate::config::DriveByWireConfig;

use super::envelope::finite_or;
use super::HoldReason;

/// One period's commanded values, road-wheel terms.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Actuation {
    pub(crate) accel: f64,
    pub(crate) brake: f64,
    pub(crate) road_wheel_rad: f64,
    pub(crate) gear: Option<Gear>,
}

/// What the frames of a period depend on besides the actuation.
pub(crate) struct FrameSet<'a> {
    cfg: &'a DriveByWireConfig,
    ugv: &'a UgvParams,
    firmware: Option<FirmwareSupport>,
    global: Option<GlobalRpt2>,
}

impl<'a> FrameSet<'a> {
    pub(crate) fn new(
        cfg: &'a DriveByWireConfig,
        ugv: &'a UgvParams,
        firmware: Option<FirmwareSupport>,
        global: Option<GlobalRpt2>,
    ) -> Self {
        Self { cfg, ugv, firmware, global }
    }

    fn supervisory_required(&self) -> bool {
        self.global.is_some_and(|g| g.supervisory_enable_required) && self.firmware.is_some_and(|f| f.supervisory_ctrl)
    }

    /// Frames while engaged: ENABLE raised on every system.
    pub(crate) fn enabled(
        &self,
        act: &Actuation,
        hold: Option<HoldReason>,
        global: &mut RollingCounter,
        supervisory: &mut RollingCounter,
    ) -> Vec<PacmodFrame> {
        let mut out = Vec::with_capacity(8);
        out.push(GlobalCmd { counter: global.next_value(), ..GlobalCmd::default() }.encode());
        if self.supervisory_required() {
            out.push(SupervisoryCtrl { enable: true, counter: supervisory.next_value() }.encode());
        }
        if self.firmware.is_some_and(|f| f.safety_brake) {
            // The safety brake backs up the service brake when PACMOD itself is in doubt.
            let apply = matches!(hold, Some(HoldReason::Estop | HoldReason::Fault));
            out.push(if apply { SafetyBrakeCmd::Apply } else { SafetyBrakeCmd::Release }.encode());
        }
        let signal = match hold {
            Some(HoldReason::Estop | HoldReason::Fault | HoldReason::SafeState | HoldReason::Deadman) => {
                TurnSignal::Hazard
            }
            _ => TurnSignal::None,
        };
        self.systems(&mut out, act, CommandFlags::ENABLED, act.gear, signal);
        out
    }

    /// Frames while not engaged: ENABLE low; while engaging, overrides are being cleared.
    pub(crate) fn disabled(
        &self,
        act: &Actuation,
        reported_gear: Option<Gear>,
        engaging: bool,
        global: &mut RollingCounter,
        supervisory: &mut RollingCounter,
    ) -> Vec<PacmodFrame> {
        let mut out = Vec::with_capacity(8);
        out.push(
            GlobalCmd { clear_overrides: engaging, counter: global.next_value(), ..GlobalCmd::default() }.encode(),
        );
        if self.supervisory_required() {
            out.push(SupervisoryCtrl { enable: engaging, counter: supervisory.next_value() }.encode());
        }
        let flags = CommandFlags { enable: false, ignore_overrides: false, clear_override: engaging };
        self.systems(&mut out, act, flags, reported_gear, TurnSignal::None);
        out
    }

    fn systems(
        &self,
        out: &mut Vec<PacmodFrame>,
        act: &Actuation,
        flags: CommandFlags,
        gear: Option<Gear>,
        signal: TurnSignal,
    ) {
        // Last line of defence: whatever the envelope computed, only clamped finite values
        // reach the encoder.
        let brake = finite_or(act.brake, 1.0).clamp(0.0, 1.0);
        let accel = if brake > 0.0 { 0.0 } else { finite_or(act.accel, 0.0).clamp(0.0, self.cfg.max_accel_pedal) };
        let max_rw = self.ugv.max_road_wheel_angle_deg.to_radians();
        let wheel = finite_or(act.road_wheel_rad, 0.0).clamp(-max_rw, max_rw) * self.ugv.steering_ratio;
        let rate = self.ugv.max_steering_rate_dps.to_radians() * self.ugv.steering_ratio;
        let encoded = [
            PedalCmd { pedal: Pedal::Brake, flags, ratio: brake }.encode(),
            PedalCmd { pedal: Pedal::Accel, flags, ratio: accel }.encode(),
            SteeringCmd {
                flags,
                position_rad: wheel.clamp(-32.767, 32.767),
                rotation_rate_rps: rate.clamp(0.0, 65.535),
            }
            .encode(),
        ];
        out.extend(encoded.into_iter().flatten());
        if let Some(gear) = gear {
            out.push(ShiftCmd { flags, gear }.encode());
        }
        out.push(TurnCmd { flags, signal }.encode());
    }
}

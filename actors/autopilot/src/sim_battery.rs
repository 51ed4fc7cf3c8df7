//! The simulated PX4's flight battery: a coulomb-counting discharge model, and what PX4
//! reports of it (SYS_STATUS and BATTERY_STATUS) and does about it (its low-battery
//! failsafe thresholds).
//!
//! Discharge: the pack draws `idle_current_a` while disarmed (avionics) and, armed,
//! `hover_current_a + current_per_mps_a · speed` (a multirotor's power rises with forward
//! speed only a little below cruise; a linear term is enough here). Charge falls by
//! `current · dt`; nothing recharges it. [`SimBattery::step`] is a pure step of (dt,
//! armed, speed): the caller gives the time, no clock is read.
//!
//! What PX4 reports: `battery_remaining` is the state of charge rounded down to a whole
//! percent (so it never reads higher than the charge is); the voltage is the pack's cells
//! times a typical LiPo open-circuit curve of the state of charge (no load sag, no
//! temperature). The defaults (6S, 10 Ah, 18 A hovering, 21 A at 5 m/s) last about half
//! an hour of flight, and about 20 minutes until the companion's default 25 % return.
//!
//! PX4's failsafe is modelled by its thresholds only: `BAT_CRIT_THR` (critical, the
//! failsafe returns to launch, as `COM_LOW_BAT_ACT = 3` does) and `BAT_EMERGEN_THR`
//! (emergency, it lands where it is). PX4's own estimator (voltage fused with coulomb
//! counting, `BAT_V_EMPTY`, `BAT_R_INTERNAL`) and its time hysteresis are not modelled.

use mavlink::dialects::common::{
    MavBatteryFunction, MavBatteryType, MavSysStatusSensor, BATTERY_STATUS_DATA, SYS_STATUS_DATA,
};
use serde::{Deserialize, Serialize};

/// A LiPo cell's open-circuit voltage against its state of charge: (fraction, volts),
/// rising. Typical published discharge curves at low rate; between points, linear.
const LIPO_CELL_CURVE: [(f64, f64); 8] =
    [(0.00, 3.30), (0.05, 3.50), (0.10, 3.65), (0.20, 3.72), (0.40, 3.80), (0.60, 3.87), (0.80, 4.00), (1.00, 4.20)];

/// The simulated pack and PX4's battery failsafe parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimBatteryConfig {
    /// Capacity, mAh (PX4's BAT1_CAPACITY).
    pub capacity_mah: f64,
    /// Cells in series (BAT1_N_CELLS).
    pub cells: u8,
    /// State of charge at start, percent.
    pub initial_percent: f64,
    /// Current drawn while disarmed (flight controller, companion, radios), amperes.
    pub idle_current_a: f64,
    /// Current drawn armed, hovering, amperes.
    pub hover_current_a: f64,
    /// Extra current per m/s of speed, armed, amperes.
    pub current_per_mps_a: f64,
    /// PX4's BAT_CRIT_THR as a percent: at or below it, armed, PX4 switches to AUTO.RTL.
    pub critical_percent: f64,
    /// PX4's BAT_EMERGEN_THR as a percent: at or below it, armed, PX4 lands where it is.
    pub emergency_percent: f64,
}

impl Default for SimBatteryConfig {
    fn default() -> Self {
        Self {
            capacity_mah: 10_000.0,
            cells: 6,
            initial_percent: 100.0,
            idle_current_a: 0.5,
            hover_current_a: 18.0,
            current_per_mps_a: 0.6,
            // PX4's defaults: BAT_CRIT_THR 0.07, BAT_EMERGEN_THR 0.05.
            critical_percent: 7.0,
            emergency_percent: 5.0,
        }
    }
}

impl glide_params::Validate for SimBatteryConfig {
    fn validate(&self, v: &mut glide_params::Validator) {
        v.range("capacity_mah", self.capacity_mah, 100.0, 1_000_000.0);
        v.check("cells", (1..=14).contains(&self.cells), "must be 1 ..= 14 cells in series");
        v.range("initial_percent", self.initial_percent, 0.0, 100.0);
        v.range("idle_current_a", self.idle_current_a, 0.0, 100.0);
        v.range("hover_current_a", self.hover_current_a, 0.0, 1000.0);
        v.range("current_per_mps_a", self.current_per_mps_a, 0.0, 100.0);
        v.range("critical_percent", self.critical_percent, 0.0, 100.0);
        v.check(
            "emergency_percent",
            (0.0..=self.critical_percent).contains(&self.emergency_percent),
            "must lie between 0 and critical_percent (PX4 lands below the level it returns at)",
        );
    }
}

/// What PX4's failsafe makes of the battery level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum BatteryLevel {
    /// Above the critical threshold.
    Normal,
    /// At or below BAT_CRIT_THR: return to launch.
    Critical,
    /// At or below BAT_EMERGEN_THR: land now.
    Emergency,
}

/// The simulated pack's state.
#[derive(Debug, Clone, PartialEq)]
pub struct SimBattery {
    cfg: SimBatteryConfig,
    /// Charge used so far, mAh.
    consumed_mah: f64,
    /// Energy used so far, joules.
    consumed_j: f64,
    /// The latest current, amperes.
    current_a: f64,
}

impl SimBattery {
    /// A pack at `cfg.initial_percent`.
    pub fn new(cfg: SimBatteryConfig) -> Self {
        let consumed_mah = cfg.capacity_mah * (1.0 - cfg.initial_percent.clamp(0.0, 100.0) / 100.0);
        Self { cfg, consumed_mah, consumed_j: 0.0, current_a: 0.0 }
    }

    /// The configuration.
    pub fn config(&self) -> &SimBatteryConfig {
        &self.cfg
    }

    /// The current drawn, amperes, armed or not, at `speed_mps`.
    pub fn current_a(&self, armed: bool, speed_mps: f64) -> f64 {
        if armed {
            self.cfg.hover_current_a + self.cfg.current_per_mps_a * speed_mps.abs()
        } else {
            self.cfg.idle_current_a
        }
    }

    /// Discharge for `dt_s` seconds (negative or non-finite: none) at the given state.
    pub fn step(&mut self, dt_s: f64, armed: bool, speed_mps: f64) {
        let dt_s = if dt_s.is_finite() { dt_s.max(0.0) } else { 0.0 };
        let speed = if speed_mps.is_finite() { speed_mps } else { 0.0 };
        let current = self.current_a(armed, speed);
        let voltage = self.voltage_v();
        self.current_a = current;
        self.consumed_mah = (self.consumed_mah + current * dt_s / 3.6).min(self.cfg.capacity_mah);
        self.consumed_j += voltage * current * dt_s;
    }

    /// State of charge, 0..=1.
    pub fn state_of_charge(&self) -> f64 {
        if self.cfg.capacity_mah <= 0.0 {
            return 0.0;
        }
        (1.0 - self.consumed_mah / self.cfg.capacity_mah).clamp(0.0, 1.0)
    }

    /// What PX4 reports as `battery_remaining`: whole percent, rounded down, 0..=100.
    pub fn remaining_percent(&self) -> i8 {
        (self.state_of_charge() * 100.0 + 1e-6).floor().clamp(0.0, 100.0) as i8
    }

    /// One cell's open-circuit voltage, volts.
    pub fn cell_voltage_v(&self) -> f64 {
        cell_voltage_v(self.state_of_charge())
    }

    /// The pack's voltage, volts.
    pub fn voltage_v(&self) -> f64 {
        self.cell_voltage_v() * f64::from(self.cfg.cells)
    }

    /// The failsafe level PX4 would see now (from the reported whole percent, as PX4
    /// compares its filtered remaining with the thresholds).
    pub fn level(&self) -> BatteryLevel {
        let pct = f64::from(self.remaining_percent());
        if pct <= self.cfg.emergency_percent {
            BatteryLevel::Emergency
        } else if pct <= self.cfg.critical_percent {
            BatteryLevel::Critical
        } else {
            BatteryLevel::Normal
        }
    }

    /// SYS_STATUS as PX4 fills it: the battery fields (and the battery sensor bit).
    pub fn sys_status(&self) -> SYS_STATUS_DATA {
        let battery = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY;
        SYS_STATUS_DATA {
            onboard_control_sensors_present: battery,
            onboard_control_sensors_enabled: battery,
            onboard_control_sensors_health: battery,
            voltage_battery: (self.voltage_v() * 1000.0).round().clamp(0.0, f64::from(u16::MAX - 1)) as u16,
            current_battery: (self.current_a * 100.0).round().clamp(0.0, f64::from(i16::MAX)) as i16,
            battery_remaining: self.remaining_percent(),
            ..SYS_STATUS_DATA::default()
        }
    }

    /// BATTERY_STATUS as PX4 fills it: per-cell voltages (unused cells `u16::MAX`), current
    /// (cA), consumed charge (mAh) and energy (hJ), remaining.
    pub fn battery_status(&self) -> BATTERY_STATUS_DATA {
        let cell_mv = (self.cell_voltage_v() * 1000.0).round() as u16;
        let mut voltages = [u16::MAX; 10];
        for v in voltages.iter_mut().take(usize::from(self.cfg.cells.min(10))) {
            *v = cell_mv;
        }
        BATTERY_STATUS_DATA {
            current_consumed: self.consumed_mah.round() as i32,
            energy_consumed: (self.consumed_j / 100.0).round() as i32,
            temperature: i16::MAX,
            voltages,
            current_battery: (self.current_a * 100.0).round().clamp(0.0, f64::from(i16::MAX)) as i16,
            id: 0,
            battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
            mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
            battery_remaining: self.remaining_percent(),
        }
    }
}

/// A LiPo cell's open-circuit voltage at state of charge `soc` (0..=1), volts.
pub(crate) fn cell_voltage_v(soc: f64) -> f64 {
    let soc = soc.clamp(0.0, 1.0);
    let i = LIPO_CELL_CURVE.iter().position(|(s, _)| *s >= soc).unwrap_or(LIPO_CELL_CURVE.len() - 1).max(1);
    let ((s0, v0), (s1, v1)) = (LIPO_CELL_CURVE[i - 1], LIPO_CELL_CURVE[i]);
    v0 + (v1 - v0) * (soc - s0) / (s1 - s0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hovering_drains_capacity_over_current() {
        let cfg = SimBatteryConfig::default();
        let mut b = SimBattery::new(cfg.clone());
        assert_eq!(b.remaining_percent(), 100);
        // 10 Ah at 18 A: 10 % is 1 Ah, 200 s.
        for _ in 0..2000 {
            b.step(0.1, true, 0.0);
        }
        assert!((b.state_of_charge() - 0.9).abs() < 1e-9, "{}", b.state_of_charge());
        assert_eq!(b.remaining_percent(), 90);
        let st = b.battery_status();
        assert_eq!((st.current_consumed, st.current_battery), (1000, 1800));
        assert_eq!(st.voltages[..6], [st.voltages[0]; 6]);
        assert_eq!(st.voltages[6..], [u16::MAX; 4]);
        let sys = b.sys_status();
        assert_eq!(sys.battery_remaining, st.battery_remaining);
        // The pack is six cells: SYS_STATUS's millivolts are six times one cell's.
        assert!((i32::from(sys.voltage_battery) - 6 * i32::from(st.voltages[0])).abs() <= 3);
        // Flying fast costs more; disarmed, only the avionics.
        assert!(b.current_a(true, 5.0) > b.current_a(true, 0.0));
        assert!(b.current_a(false, 5.0) < 1.0);
    }

    #[test]
    fn the_failsafe_levels_follow_px4s_thresholds() {
        let at = |pct: f64| SimBattery::new(SimBatteryConfig { initial_percent: pct, ..Default::default() }).level();
        // PX4 compares the reported whole percent: 7.9 % reads 7 %.
        assert_eq!(at(8.0), BatteryLevel::Normal);
        assert_eq!(at(7.9), BatteryLevel::Critical);
        assert_eq!(at(5.0), BatteryLevel::Emergency);
        assert_eq!(at(0.0), BatteryLevel::Emergency);
    }

    #[test]
    fn the_cell_curve_spans_empty_to_full() {
        assert!((cell_voltage_v(0.0) - 3.30).abs() < 1e-12 && (cell_voltage_v(1.0) - 4.20).abs() < 1e-12);
        assert!((cell_voltage_v(0.3) - 3.76).abs() < 1e-9);
    }

    proptest! {
        /// Whatever the steps, remaining never rises and stays in 0..=100; the voltage
        /// falls with it.
        #[test]
        fn remaining_never_rises_and_stays_in_range(
            initial in 0.0f64..=100.0,
            steps in proptest::collection::vec((-1.0f64..30.0, any::<bool>(), -10.0f64..20.0), 1..200),
        ) {
            let mut b = SimBattery::new(SimBatteryConfig { initial_percent: initial, ..Default::default() });
            let (mut pct, mut mv) = (b.remaining_percent(), b.sys_status().voltage_battery);
            for (dt, armed, speed) in steps {
                b.step(dt, armed, speed);
                let (p, v) = (b.remaining_percent(), b.sys_status().voltage_battery);
                prop_assert!((0..=100).contains(&p));
                prop_assert!(p <= pct && v <= mv, "{pct} -> {p}, {mv} -> {v}");
                (pct, mv) = (p, v);
            }
        }
    }
}

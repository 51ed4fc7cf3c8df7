//! The drive-by-wire child of a vehicle's tree and its brake-hold safe state.
//!
//! One PACMOD per vehicle, whatever the incarnation: under [`Hardware::Real`] each
//! incarnation opens the configured SocketCAN interface (or cannelloni tunnel); under
//! [`Hardware::Simulated`] all incarnations, the live world and the brake hold share one
//! [`SimPacmod`] on one clock.
//! The [`FirmwareMemory`] is made once here, so a restarted actor resumes (keeps braking an
//! enabled PACMOD) within PACMOD's 100 ms timeout. The child restarts with
//! [`Backoff::NONE`]: while it is down nobody commands the brake.

use std::fs::OpenOptions;
use std::io::{self, BufWriter, Write};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use crate::actor::{DbwActorMsg, DriveByWireActor, DriveByWireArgs, FirmwareMemory, ModeObserver, SafeStateProbe};
use crate::bus::{open_bus, BlockingUdpCan, BusError, DbwBus, FrameObserver, LoggedBus, VehicleBus};
use crate::codec::PacmodFrame;
use crate::config::CanOverUdp;
use crate::core::DriveByWire;
use crate::safe_state::{BlockingBus, BlockingSocketCan, BrakeHold, ObservedBus};
use crate::sim_pacmod::{SimPacmod, SimPacmodBus, SimPacmodScript};
use crate::DriveByWireConfig;
use glide_runtime::config::UgvParams;
use glide_runtime::supervisor::{
    Backoff, ChildSpec, Hardware, OperatorReset, RestartIntensity, RestartType, SafeState, StartError, TreeMode,
};
use tokio::time::Instant;

/// The child's name in the tree (`ugv/drive-by-wire`).
pub const CHILD_NAME: &str = "drive-by-wire";

/// The simulated PACMOD every simulated bus of this vehicle shares, with its clock origin.
#[derive(Clone, Debug)]
pub struct SharedPacmod {
    pacmod: Arc<Mutex<SimPacmod>>,
    start: Instant,
}

impl SharedPacmod {
    /// A PACMOD in manual mode whose clock starts now.
    pub fn new() -> Self {
        Self { pacmod: Arc::new(Mutex::new(SimPacmod::new(SimPacmodScript::default()))), start: Instant::now() }
    }

    /// Lock it (a panic while holding it leaves a PACMOD that is consistent per call).
    pub fn lock(&self) -> MutexGuard<'_, SimPacmod> {
        self.pacmod.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Its clock: µs since [`SharedPacmod::start`], the time every user of this PACMOD hands
    /// to [`SimPacmod::handle_frame`] and [`SimPacmod::reports`].
    pub fn now_us(&self) -> u64 {
        self.start.elapsed().as_micros() as u64
    }

    /// Its clock's origin (µs 0) on tokio's clock: reports fall due at
    /// `start() + next_report_us()`.
    pub fn start(&self) -> Instant {
        self.start
    }

    fn bus(&self) -> SimPacmodBus {
        SimPacmodBus::shared(self.pacmod.clone(), self.start)
    }
}

impl Default for SharedPacmod {
    fn default() -> Self {
        Self::new()
    }
}

/// The brake hold's view of the shared simulated PACMOD, on its clock.
struct SharedPacmodBlocking(SharedPacmod);

impl BlockingBus for SharedPacmodBlocking {
    fn drain(&mut self, _now_us: u64) -> Vec<PacmodFrame> {
        let now = self.0.now_us();
        self.0.lock().reports(now)
    }

    fn send(&mut self, frame: &PacmodFrame, _now_us: u64) -> Result<(), BusError> {
        let now = self.0.now_us();
        self.0.lock().handle_frame(frame, now);
        Ok(())
    }
}

/// Why a simulated bus's candump log could not be opened.
fn open_log(cfg: &DriveByWireConfig) -> io::Result<Box<dyn Write + Send>> {
    Ok(match &cfg.candump_log {
        Some(path) => Box::new(BufWriter::new(OpenOptions::new().create(true).append(true).open(path)?)),
        None => Box::new(io::sink()),
    })
}

/// The bus of one incarnation, its frames shown to `frames` if given.
fn bus_for(
    cfg: &DriveByWireConfig,
    hardware: Hardware,
    sim: &Option<SharedPacmod>,
    frames: &Option<FrameObserver<PacmodFrame>>,
) -> Result<VehicleBus, String> {
    let bus = match (hardware, sim) {
        (Hardware::Simulated, Some(sim)) => {
            let log = open_log(cfg).map_err(|e| format!("candump log: {e}"))?;
            LoggedBus::new(DbwBus::Simulated(sim.bus()), log)
        }
        (Hardware::Simulated, None) => return Err("simulated hardware without a simulated PACMOD".into()),
        (Hardware::Real, _) => open_bus(cfg, None).map_err(|e| e.to_string())?,
    };
    Ok(match frames {
        Some(observer) => bus.observed(observer.clone()),
        None => bus,
    })
}

/// The drive-by-wire child: permanent, no backoff, 3 restarts per second at most (a bus
/// that cannot be opened then escalates to the root, whose safe state brakes on its own
/// connection). Every PACMOD frame the actor sends or receives is shown to `frames`, if
/// given (the flight recorder); every incarnation tells `modes`, if given, its mode.
pub fn child(
    cfg: DriveByWireConfig,
    ugv: UgvParams,
    memory: FirmwareMemory,
    sim: Option<SharedPacmod>,
    frames: Option<FrameObserver<PacmodFrame>>,
    modes: Option<ModeObserver>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        let bus = bus_for(&cfg, ctx.hardware(), &sim, &frames).map_err(StartError::Factory)?;
        let core = memory.core(cfg.clone(), ugv.clone());
        let view = ctx.tree().clone();
        let safe_state: SafeStateProbe = Arc::new(move || view.mode() == TreeMode::SafeState);
        let args = DriveByWireArgs {
            bus,
            core,
            memory: memory.clone(),
            safe_state: Some(safe_state),
            alarms: Some(ctx.alarms().clone()),
            modes: modes.clone(),
        };
        Ok((DriveByWireActor::<VehicleBus>::default(), args))
    })
    .with_backoff(Backoff::NONE)
    .with_intensity(RestartIntensity { max_restarts: 3, period: Duration::from_secs(1) })
}

/// The drive-by-wire actor's message type (for handles).
pub type DbwPeerMsg = DbwActorMsg;

/// The UGV's safe state: brake frames on the vehicle's own PACMOD connection until the
/// operator resets, resumed from the remembered firmware so PACMOD stays enabled and held.
pub struct UgvBrakeHold {
    cfg: DriveByWireConfig,
    ugv: UgvParams,
    memory: FirmwareMemory,
    sim: Option<SharedPacmod>,
    frames: Option<FrameObserver<PacmodFrame>>,
}

impl UgvBrakeHold {
    /// The hold for this vehicle: on `sim` when simulated, else on the configured cannelloni
    /// tunnel (`can_over_udp`) or SocketCAN interface. The tunnel binds the actor's address:
    /// the safe state engages before the tree's actors are stopped, so the hold tries again
    /// every period until the actor has let it go (braking itself until then).
    pub fn new(cfg: DriveByWireConfig, ugv: UgvParams, memory: FirmwareMemory, sim: Option<SharedPacmod>) -> Self {
        Self { cfg, ugv, memory, sim, frames: None }
    }

    /// The same hold, showing every frame it sends and receives to `frames`.
    pub fn observed(mut self, frames: Option<FrameObserver<PacmodFrame>>) -> Self {
        self.frames = frames;
        self
    }

    /// Hold over `bus` until the operator's reset.
    fn run<B: BlockingBus>(&self, bus: B, core: DriveByWire, reset: &OperatorReset) {
        match &self.frames {
            Some(o) => BrakeHold::new(ObservedBus::new(bus, o.clone()), core).run(|p| reset.wait_timeout(p)),
            None => BrakeHold::new(bus, core).run(|p| reset.wait_timeout(p)),
        }
    }
}

impl SafeState for UgvBrakeHold {
    fn name(&self) -> &str {
        "brake-hold"
    }

    fn hold(&self, reset: &OperatorReset) {
        let core = self.memory.core(self.cfg.clone(), self.ugv.clone());
        match &self.sim {
            Some(sim) => self.run(SharedPacmodBlocking(sim.clone()), core, reset),
            None => match &core.config().can_over_udp {
                Some(udp) => {
                    let period = Duration::from_micros(core.config().period_us());
                    if let Some(bus) = open_udp_hold(udp, period, reset) {
                        self.run(bus, core, reset);
                    }
                }
                None => match BlockingSocketCan::open(&core.config().interface) {
                    Ok(bus) => self.run(bus, core, reset),
                    Err(e) => {
                        // Nothing to brake with: PACMOD reverts to manual within 100 ms.
                        tracing::error!(error = %e, "brake hold: no CAN bus; PACMOD reverts to manual");
                        reset.wait();
                    }
                },
            },
        }
    }
}

/// The hold's end of the tunnel, once it can be bound: until the drive-by-wire actor is
/// stopped its bus holds the address (and it brakes itself, seeing the safe state), so try
/// every `period` until then; `None` if the operator resets first.
fn open_udp_hold(udp: &CanOverUdp, period: Duration, reset: &OperatorReset) -> Option<BlockingUdpCan> {
    let mut failing = false;
    loop {
        match BlockingUdpCan::from_config(udp) {
            Ok(bus) => {
                if failing {
                    tracing::info!(bind = %udp.bind, "brake hold: CAN-over-UDP address bound");
                }
                return Some(bus);
            }
            Err(e) => {
                if !failing {
                    tracing::warn!(error = %e, "brake hold: CAN-over-UDP address not free yet; trying every period");
                    failing = true;
                }
                if reset.wait_timeout(period) {
                    return None;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actor::DbwMsg;
    use crate::core::{DbwStatus, Mode, OperatorRequest};
    use glide_runtime::supervisor::{Handle, SafeStateSet, Strategy, SupervisionTree, SupervisorSpec};

    /// Liveness deadline on the real clock (the simulated PACMOD runs on tokio's clock).
    const DEADLINE: Duration = Duration::from_secs(30);

    async fn status(h: &Handle<DbwActorMsg>) -> Option<DbwStatus> {
        h.call(DbwActorMsg::Status, Duration::from_millis(500)).await.ok()
    }

    async fn until(h: &Handle<DbwActorMsg>, what: &str, pred: impl Fn(&DbwStatus) -> bool) -> DbwStatus {
        let end = std::time::Instant::now() + DEADLINE;
        loop {
            if let Some(s) = status(h).await {
                if pred(&s) {
                    return s;
                }
            }
            assert!(std::time::Instant::now() < end, "{what} not reached within {DEADLINE:?}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_restarted_drive_by_wire_resumes_on_the_same_pacmod_and_keeps_it_enabled() {
        let sim = SharedPacmod::new();
        let seen = Arc::new(Mutex::new(Vec::new()));
        let modes: ModeObserver = {
            let seen = seen.clone();
            Arc::new(move |m| seen.lock().unwrap().push(m))
        };
        let spec = SupervisorSpec::new(Strategy::OneForOne).child(child(
            DriveByWireConfig::default(),
            UgvParams::default(),
            FirmwareMemory::default(),
            Some(sim.clone()),
            None,
            Some(modes),
        ));
        let tree =
            SupervisionTree::new("ugv", spec, Arc::new(SafeStateSet::new(Vec::new())), Hardware::Simulated).unwrap();
        tree.start().await.unwrap();
        let h = tree.registry().handle::<DbwActorMsg>(CHILD_NAME).unwrap();
        until(&h, "standby (firmware known)", |s| s.mode == Mode::Standby).await;
        h.send(DbwActorMsg::Input(DbwMsg::Request(OperatorRequest::Engage))).unwrap();
        until(&h, "engaged", |s| s.mode == Mode::Engaged).await;
        assert!(sim.lock().actuators().enabled);

        tree.kill(CHILD_NAME).unwrap();
        let end = std::time::Instant::now() + DEADLINE;
        while tree.registry().status_of(CHILD_NAME).unwrap().incarnation < 2 {
            assert!(std::time::Instant::now() < end, "not restarted within {DEADLINE:?}");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        // The new incarnation knows the firmware (no second-long wait for the version
        // report) and found the same PACMOD still enabled: it brakes, held, until an
        // explicit engage, instead of letting PACMOD fall back to manual.
        let s = until(&h, "resumed", |s| s.mode != Mode::Resuming).await;
        assert!(s.firmware.is_some());
        assert_eq!(s.mode, Mode::Engaged, "{s:?}");
        assert!(s.hold.is_some(), "a resumed drive-by-wire holds the brake: {s:?}");
        assert!(sim.lock().actuators().enabled, "PACMOD fell back to manual across the restart");
        assert_eq!(tree.registry().status_of(CHILD_NAME).unwrap().restarts, 1);
        tree.shutdown().await.unwrap();
        // Each incarnation told the observer its mode at start and at every change.
        let seen = seen.lock().unwrap().clone();
        let first_engaged = seen.iter().position(|m| *m == Mode::Engaged).expect("engaged reported");
        assert_eq!(seen[0], Mode::AwaitingFirmware, "{seen:?}");
        assert!(seen[..first_engaged].contains(&Mode::Standby), "{seen:?}");
        assert!(seen[first_engaged..].contains(&Mode::Resuming), "the new incarnation resumes: {seen:?}");
        assert_eq!(seen.last(), Some(&Mode::Engaged), "{seen:?}");
    }
}

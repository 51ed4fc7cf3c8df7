//! The thin actor shell around [`PlannerCore`]: it forwards each input to the core and
//! hands each new plan to a sink the tree wires up (tracking control and scout tasking).
//!
//! The core runs in this process, or — `[supervisor.children.planner] isolation =
//! "process"` — in a child process of the supervisor (the same binary, hidden subcommand
//! `__isolated-child --child planner`), reached over iceoryx2 ([`crate::isolated`]). The
//! mailbox stays here either way, so peers' handles do not change. When the child exits
//! (SIGKILL, a crash) or does not answer in time, this actor fails and the supervisor
//! restarts it with a fresh process; `glide status` lists it as `process`, with its pid.
//! Every incarnation starts from the latest window, pose and target ([`LatestInputs`]), so
//! a restarted planner replans at once.

use std::sync::{Arc, Mutex, MutexGuard};

use glide_messages::local::{Plan, PlanStatus};
use glide_runtime::config::UgvParams;
use glide_runtime::isolation::{failure, fatal, CallFailure, ExitReport, IsolatedClient, ProcessChildArgs};
use glide_runtime::supervisor::{ChildSpec, OsPid, RestartType};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};

use crate::core::{LatestInputs, PlannerCore, PlannerInput};
use crate::isolated::{decode_reply, encode_request};
use crate::PlannerConfig;

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "planner";

/// Where plans go.
pub type PlanSink = Arc<dyn Fn(Plan) + Send + Sync>;

/// What the planner actor accepts: the core's inputs, and the end of its child process.
#[derive(Debug)]
pub enum PlannerMsg {
    /// One input of the core (window, pose, target, replan), as the role's wiring delivers it.
    Input(PlannerInput),
    /// The planner's child process ended (sent by its watcher when isolated): fails this
    /// incarnation, so the supervisor restarts it with a fresh process.
    Exited(ExitReport),
}

impl From<PlannerInput> for PlannerMsg {
    fn from(input: PlannerInput) -> Self {
        Self::Input(input)
    }
}

/// What the planner's tap is shown as its state: the core's, and the plan number last taken.
pub type PlannerKeyframe = (crate::core::PlannerState, u64);

/// The planner actor (stateless value; the core is its state).
#[derive(Debug, Clone, Copy, Default)]
pub struct PlannerActor;

/// What a planner actor starts from.
pub struct PlannerArgs {
    /// Search and replan config.
    pub config: PlannerConfig,
    /// Vehicle limits.
    pub ugv: UgvParams,
    /// Where plans go.
    pub sink: PlanSink,
    /// Run the core in a child process started like this (`None`: in this process).
    pub isolation: Option<ProcessChildArgs>,
    /// Where the child's pid goes for `glide status`.
    pub os_pid: Option<OsPid>,
    /// The latest inputs, kept across incarnations.
    pub latest: Arc<Mutex<LatestInputs>>,
    /// Sees every step of the core, and its state when it asks (the flight recorder; an
    /// isolated core's state is in its child process, and is never shown).
    pub tap: CoreTap<PlannerInput, Plan, PlannerKeyframe>,
}

enum Engine {
    Local(Box<PlannerCore>),
    Isolated(Box<IsolatedClient>),
}

/// The actor's state.
pub struct PlannerState {
    engine: Engine,
    sink: PlanSink,
    latest: Arc<Mutex<LatestInputs>>,
    /// The status of this incarnation's last plan (a change is logged).
    last_status: Option<PlanStatus>,
    tap: CoreTap<PlannerInput, Plan, PlannerKeyframe>,
}

impl PlannerState {
    fn latest(&self) -> MutexGuard<'_, LatestInputs> {
        self.latest.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Give `input` to the core; a plan it makes goes to the sink. Fails when the isolated
    /// child is gone, hung, or answers with something that is not a plan.
    async fn take(&mut self, input: PlannerInput) -> Result<(), ActorProcessingErr> {
        let seq = self.latest().take_seq();
        let stamp_us = glide_runtime::clock::monotonic_us();
        let seen = self.tap.as_ref().map(|_| input.clone());
        let latest = &self.latest;
        let unanswered = |why: &str, client: &IsolatedClient| {
            latest.lock().unwrap_or_else(|p| p.into_inner()).give_back_seq(seq);
            failure(client, why)
        };
        let plan = match &mut self.engine {
            Engine::Local(core) => core.on(input, seq, stamp_us),
            Engine::Isolated(client) => match client.call(&encode_request(&input, seq, stamp_us)).await {
                Ok(reply) => decode_reply(&reply).map_err(|e| unanswered(&format!("sent a bad reply: {e}"), client))?,
                Err(CallFailure::Actor(why)) => {
                    tracing::warn!(child = client.name(), %why, "the isolated planner refused an input");
                    None
                }
                Err(e) => return Err(unanswered(&fatal(&e).unwrap_or_else(|| e.to_string()), client)),
            },
        };
        if let (Some(tap), Some(input)) = (&self.tap, seen) {
            tap.step(stamp_us, input, plan.as_slice());
        }
        if let Engine::Local(core) = &self.engine {
            let latest = &self.latest;
            tap::keyframe(&self.tap, stamp_us, || {
                (core.snapshot(), latest.lock().unwrap_or_else(|p| p.into_inner()).last_seq())
            });
        }
        if let Some(plan) = plan {
            if self.last_status != Some(plan.status) {
                self.last_status = Some(plan.status);
                tracing::info!(seq = plan.seq, status = ?plan.status, length_m = plan.length_m(), "new plan status");
            }
            (self.sink)(plan);
        }
        Ok(())
    }
}

impl Actor for PlannerActor {
    type Msg = PlannerMsg;
    type State = PlannerState;
    type Arguments = PlannerArgs;

    async fn pre_start(
        &self,
        myself: ActorRef<Self::Msg>,
        args: PlannerArgs,
    ) -> Result<PlannerState, ActorProcessingErr> {
        let engine = match args.isolation {
            None => Engine::Local(Box::new(PlannerCore::new(args.config, &args.ugv))),
            Some(child) => {
                let on_exit = move |report| {
                    let _ = myself.cast(PlannerMsg::Exited(report));
                };
                Engine::Isolated(Box::new(IsolatedClient::start(child, args.os_pid, on_exit).await?))
            }
        };
        tap::started(&args.tap, glide_runtime::clock::monotonic_us());
        let mut state = PlannerState { engine, sink: args.sink, latest: args.latest, last_status: None, tap: args.tap };
        let replay = state.latest().replay();
        for input in replay {
            state.take(input).await?;
        }
        Ok(state)
    }

    async fn handle(
        &self,
        _myself: ActorRef<Self::Msg>,
        msg: PlannerMsg,
        state: &mut PlannerState,
    ) -> Result<(), ActorProcessingErr> {
        let input = match msg {
            PlannerMsg::Input(input) => input,
            PlannerMsg::Exited(report) => match &state.engine {
                Engine::Isolated(client) => return Err(failure(client, &report.to_string())),
                Engine::Local(_) => {
                    tracing::warn!(%report, "ignored a child-process exit: this planner runs in-process");
                    return Ok(());
                }
            },
        };
        state.latest().record(&input);
        state.take(input).await
    }

    async fn post_stop(
        &self,
        _myself: ActorRef<Self::Msg>,
        state: &mut PlannerState,
    ) -> Result<(), ActorProcessingErr> {
        if let Engine::Isolated(client) = &mut state.engine {
            client.stop().await;
        }
        Ok(())
    }
}

/// The supervision child spec of the planner actor (`"planner"`, permanent), its core in
/// this process, or in a child process started as `isolation` says (kind `process`).
pub fn child(
    config: PlannerConfig,
    ugv: UgvParams,
    sink: PlanSink,
    isolation: Option<ProcessChildArgs>,
    tap: CoreTap<PlannerInput, Plan, PlannerKeyframe>,
) -> ChildSpec {
    let latest = Arc::new(Mutex::new(LatestInputs::default()));
    let process = isolation.is_some();
    let spec = ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        Ok((
            PlannerActor,
            PlannerArgs {
                config: config.clone(),
                ugv: ugv.clone(),
                sink: sink.clone(),
                isolation: isolation.clone(),
                os_pid: Some(ctx.os_pid()),
                latest: latest.clone(),
                tap: tap.clone(),
            },
        ))
    });
    if process {
        spec.as_process()
    } else {
        spec
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use glide_mapping::evidence::Source;
    use glide_mapping::{Mapper, MappingConfig};
    use glide_messages::geometry::{Point2, Pose2};
    use glide_messages::grid::CellState;
    use glide_messages::local::GridUpdate;

    use super::*;

    #[tokio::test]
    async fn plans_on_target_and_only_replans_when_the_rule_says() {
        let got: Arc<Mutex<Vec<Plan>>> = Arc::default();
        let sink_got = got.clone();
        let sink: PlanSink = Arc::new(move |p| sink_got.lock().unwrap().push(p));
        let args = PlannerArgs {
            config: PlannerConfig::default(),
            ugv: UgvParams::default(),
            sink,
            isolation: None,
            os_pid: None,
            latest: Arc::default(),
            tap: None,
        };
        let (actor, handle) = Actor::spawn(None, PlannerActor, args).await.unwrap();
        let mut mapper = Mapper::new(MappingConfig::default(), &UgvParams::default());
        let publish = |m: &mut Mapper| {
            let change = m.refresh(Point2::default()).unwrap();
            let v = m.view();
            GridUpdate { geometry: v.geometry, cells: Arc::from(v.cells), change, encloses_area: false }
        };
        actor.send_message(PlannerMsg::from(PlannerInput::Map(publish(&mut mapper)))).unwrap();
        actor.send_message(PlannerMsg::from(PlannerInput::Pose(Pose2::default()))).unwrap();
        actor.send_message(PlannerMsg::from(PlannerInput::Target(Some(Point2::new(30.0, 0.0))))).unwrap();
        // Free space revealed off the path: no replan.
        mapper.map_mut().observe((-40, 40), false, Source::Aerial);
        actor.send_message(PlannerMsg::from(PlannerInput::Map(publish(&mut mapper)))).unwrap();
        // An obstacle on the path: replan.
        for x in 28..32 {
            for y in -2..2 {
                mapper.map_mut().observe((x, y), true, Source::Aerial);
            }
        }
        actor.send_message(PlannerMsg::from(PlannerInput::Map(publish(&mut mapper)))).unwrap();
        actor.drain().unwrap();
        handle.await.unwrap();
        let got = got.lock().unwrap();
        assert_eq!(got.len(), 2, "one plan for the target, one for the blocking obstacle");
        assert!(got.iter().all(|p| p.status == PlanStatus::ReachesGoal));
        assert!(got[1].seq > got[0].seq);
        let v = mapper.view();
        assert!(got[1].poses.iter().all(|p| v.state_at(p.position()) != CellState::Occupied));
    }
}

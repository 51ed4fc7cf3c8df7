//! The delivery protocol in lock-step over a simulated medium that loses, duplicates,
//! corrupts, delays and reorders frames and partitions vehicles, with vehicles crashing
//! and restarting from their durable state: thousands of seeded schedules, each checked
//! against every stream's invariant.

mod support;

use std::collections::{BTreeMap, BTreeSet};

use glide_link::{DeliveryConfig, MessageId, RejectReason, Stream, StreamClass};
use glide_messages::VehicleId;

use support::messages;
use support::rng::Rng;
use support::sim::{MediumConfig, Sim, SimConfig};

const SEARCH: VehicleId = VehicleId(1);
const SCOUT: VehicleId = VehicleId(2);
const UGV: VehicleId = VehicleId(3);
const FLEET: [VehicleId; 3] = [SEARCH, SCOUT, UGV];
const LIFETIME_US: u64 = 400_000;

fn delivery() -> DeliveryConfig {
    DeliveryConfig {
        window: 16,
        initial_rto_us: 60_000,
        min_rto_us: 5_000,
        max_rto_us: 400_000,
        keepalive_us: 100_000,
        peer_silence_us: 300_000,
        ..DeliveryConfig::default()
    }
}

/// What the application does, and what befalls the fleet, at one time.
enum Event {
    Send(VehicleId, Vec<VehicleId>, glide_messages::WireMessage),
    Crash(VehicleId, u64),
}

fn others(id: VehicleId) -> Vec<VehicleId> {
    FLEET.into_iter().filter(|v| *v != id).collect()
}

/// A random schedule: the workload of a short mission and the faults that hit it.
fn schedule(rng: &mut Rng, sim: &mut Sim, duration_us: u64, crashes: bool) -> Vec<(u64, Event)> {
    let mut events = Vec::new();
    let at = |rng: &mut Rng| rng.range(0, duration_us);
    for n in 0..rng.range(3, 10) {
        events.push((at(rng), Event::Send(SEARCH, others(SEARCH), messages::victim(SEARCH, n))));
    }
    for n in 0..rng.range(10, 30) {
        let msg = if n % 3 == 2 { messages::observed(SCOUT, n) } else { messages::obstacle(SCOUT, n) };
        events.push((at(rng), Event::Send(SCOUT, others(SCOUT), msg)));
    }
    for n in 0..rng.range(0, 3) {
        events.push((at(rng), Event::Send(UGV, others(UGV), messages::recovery(UGV, n))));
    }
    let mut t = rng.range(0, 100_000);
    let mut n = 0;
    while t < duration_us {
        events.push((t, Event::Send(UGV, vec![SCOUT], messages::scout_task(UGV, SCOUT, n))));
        t += rng.range(50_000, 150_000);
        n += 1;
    }
    for id in FLEET {
        let mut t = rng.range(0, 50_000);
        let mut n = 0;
        while t < duration_us {
            events.push((t, Event::Send(id, others(id), messages::vehicle_state(id, n))));
            if n % 5 == 0 {
                events.push((t, Event::Send(id, others(id), messages::heartbeat(id, n))));
            }
            t += rng.range(30_000, 70_000);
            n += 1;
        }
    }
    for _ in 0..rng.range(0, 4) {
        let start = rng.range(0, duration_us);
        let a = FLEET[rng.range(0, 3) as usize];
        let b = FLEET[rng.range(0, 3) as usize];
        if a != b {
            sim.partitions.push((start, start + rng.range(50_000, 800_000), a, b));
        }
    }
    if crashes {
        for _ in 0..rng.range(0, 5) {
            let id = FLEET[rng.range(0, 3) as usize];
            events.push((at(rng), Event::Crash(id, rng.range(0, 400_000))));
        }
    }
    events.sort_by_key(|(t, _)| *t);
    events
}

fn random_medium(rng: &mut Rng) -> MediumConfig {
    let delay_min_us = rng.range(100, 5_000);
    MediumConfig {
        loss: rng.range(0, 30) as f64 / 100.0,
        duplicate: rng.range(0, 10) as f64 / 100.0,
        corrupt: rng.range(0, 3) as f64 / 100.0,
        delay_min_us,
        delay_max_us: delay_min_us + rng.range(0, 30_000),
        stall: rng.range(0, 3) as f64 / 100.0,
        stall_max_us: 1_500_000,
    }
}

/// Totals over every schedule of a test, printed at its end.
#[derive(Debug, Default)]
struct Totals {
    schedules: u64,
    sent: u64,
    delivered: u64,
    scout_tasks_sent: u64,
    scout_tasks_delivered: u64,
    crashes_lost_uncommitted: u64,
    frames_dropped: u64,
    rejected: BTreeMap<String, u64>,
}

fn run_schedule(seed: u64, crashes: bool, totals: &mut Totals) {
    let mut rng = Rng::new(seed.wrapping_mul(0xA24B_AED4_963E_E407));
    let config = SimConfig {
        vehicles: FLEET.to_vec(),
        medium: random_medium(&mut rng),
        delivery: delivery(),
        scout_task_lifetime_us: LIFETIME_US,
        commit_latency_max_us: rng.range(0, 30_000),
    };
    let mut sim = Sim::new(seed, config);
    let duration = 1_500_000;
    for (t, event) in schedule(&mut rng, &mut sim, duration, crashes) {
        sim.run_until(t);
        match event {
            Event::Send(from, dests, msg) => {
                for dest in dests {
                    sim.send(from, dest, msg.clone());
                }
            }
            Event::Crash(id, down) => sim.crash(id, down),
        }
    }
    // Drain: the faults stop (the medium still loses and reorders) and every vehicle is
    // up; everything durable must arrive.
    sim.run_until(duration + 400_000);
    let deadline = duration + 60_000_000;
    while !settled(&sim) {
        assert!(sim.now < deadline, "seed {seed}: not settled by {deadline} µs\n{}", report(&sim));
        let next = sim.now + 100_000;
        sim.run_until(next);
    }
    if let Err(e) = check(&sim) {
        panic!("seed {seed}: {e}\n{}", report(&sim));
    }
    totals.schedules += 1;
    totals.sent += sim.sent.len() as u64;
    totals.delivered += sim.got.len() as u64;
    totals.scout_tasks_sent += sim.sent.iter().filter(|s| s.id.stream == Stream::ScoutTask).count() as u64;
    totals.scout_tasks_delivered += sim.got.iter().filter(|g| g.id.stream == Stream::ScoutTask).count() as u64;
    totals.crashes_lost_uncommitted += sim.lost_uncommitted;
    totals.frames_dropped += sim.dropped;
    for node in &sim.nodes {
        if let Some(e) = &node.endpoint {
            for (reason, n) in e.counters().rejected.iter() {
                *totals.rejected.entry(reason.to_string()).or_default() += n;
            }
        }
    }
}

fn report(sim: &Sim) -> String {
    let mut out = format!("t={} sent={} got={}\n", sim.now, sim.sent.len(), sim.got.len());
    for node in &sim.nodes {
        if let Some(e) = &node.endpoint {
            out += &format!("{}: epoch {} {:?}\n", node.id, e.epoch(), e.counters());
            for peer in FLEET {
                for s in Stream::ALL {
                    let q = e.queued(peer, s);
                    if q > 0 {
                        out += &format!("  queued to {peer} {s}: {q}\n");
                    }
                }
            }
        }
    }
    out
}

/// Every durable never-drop message delivered, and every latest-only stream's newest.
fn settled(sim: &Sim) -> bool {
    let got: BTreeSet<(VehicleId, MessageId)> = sim.got.iter().map(|g| (g.receiver, g.id)).collect();
    let mut newest: BTreeMap<(VehicleId, VehicleId, Stream), MessageId> = BTreeMap::new();
    for s in &sim.sent {
        match s.id.stream.class() {
            StreamClass::NeverDrop => {
                if !got.contains(&(s.dest, s.id)) {
                    return false;
                }
            }
            StreamClass::LatestOnly => {
                newest.insert((s.id.source, s.dest, s.id.stream), s.id);
            }
            StreamClass::Expiring => {}
        }
    }
    newest.iter().all(|(&(_, dest, _), id)| got.contains(&(dest, *id)))
}

fn check(sim: &Sim) -> Result<(), String> {
    let sent: BTreeMap<(VehicleId, MessageId), &support::sim::SentRecord> =
        sim.sent.iter().map(|s| ((s.dest, s.id), s)).collect();
    // Nothing delivered that was not sent durably, and byte for byte what was sent.
    for g in &sim.got {
        let s = sent.get(&(g.receiver, g.id)).ok_or_else(|| format!("{} got {:?}, never sent", g.receiver, g.id))?;
        if s.message != g.message {
            return Err(format!("{:?} arrived altered", g.id));
        }
    }
    // No message twice within one run of the receiver.
    let mut seen = BTreeSet::new();
    for g in &sim.got {
        if !seen.insert((g.receiver, g.incarnation, g.id)) {
            return Err(format!("{} got {:?} twice in one run", g.receiver, g.id));
        }
    }
    // Never-drop: after dedupe by identity, exactly what was sent, in the order sent.
    let mut expected: BTreeMap<(VehicleId, VehicleId, Stream), Vec<MessageId>> = BTreeMap::new();
    for s in sim.sent.iter().filter(|s| s.id.stream.class() == StreamClass::NeverDrop) {
        expected.entry((s.id.source, s.dest, s.id.stream)).or_default().push(s.id);
    }
    let mut delivered: BTreeMap<(VehicleId, VehicleId, Stream), Vec<MessageId>> = BTreeMap::new();
    let mut first = BTreeSet::new();
    for g in sim.got.iter().filter(|g| g.id.stream.class() == StreamClass::NeverDrop) {
        if first.insert((g.receiver, g.id)) {
            delivered.entry((g.id.source, g.receiver, g.id.stream)).or_default().push(g.id);
        }
    }
    for (key, ids) in &expected {
        let got = delivered.get(key).map(Vec::as_slice).unwrap_or(&[]);
        if got != ids.as_slice() {
            return Err(format!("{key:?}: sent {} delivered {}: {:?} vs {:?}", ids.len(), got.len(), ids, got));
        }
    }
    // Latest-only: within one run of the receiver, never older after newer; the newest
    // sent was delivered.
    let mut last: BTreeMap<(VehicleId, u32, VehicleId, Stream), (u32, u64)> = BTreeMap::new();
    for g in sim.got.iter().filter(|g| g.id.stream.class() == StreamClass::LatestOnly) {
        let key = (g.receiver, g.incarnation, g.id.source, g.id.stream);
        let now = (g.id.epoch, g.id.seq);
        if last.get(&key).is_some_and(|prev| *prev >= now) {
            return Err(format!("{:?}: {:?} delivered after a newer one", key, g.id));
        }
        last.insert(key, now);
    }
    // Expiring: before its lifetime, at most once ever, never after a newer one.
    let mut newest: BTreeMap<(VehicleId, VehicleId), (u32, u64)> = BTreeMap::new();
    for g in sim.got.iter().filter(|g| g.id.stream.class() == StreamClass::Expiring) {
        let s = sent[&(g.receiver, g.id)];
        let age = g.at - s.created_at;
        if age >= LIFETIME_US {
            return Err(format!("{:?} delivered {age} µs after it was made (lifetime {LIFETIME_US})", g.id));
        }
        let key = (g.receiver, g.id.source);
        if newest.get(&key).is_some_and(|prev| *prev >= (g.id.epoch, g.id.seq)) {
            return Err(format!("{:?} delivered again or after a newer task", g.id));
        }
        newest.insert(key, (g.id.epoch, g.id.seq));
    }
    Ok(())
}

fn print_totals(name: &str, totals: &Totals) {
    eprintln!(
        "{name}: {} schedules, {} durable sends, {} deliveries, scout tasks {}/{} delivered, \
         {} sends lost uncommitted in crashes, {} frames dropped by the medium, rejected {:?}",
        totals.schedules,
        totals.sent,
        totals.delivered,
        totals.scout_tasks_delivered,
        totals.scout_tasks_sent,
        totals.crashes_lost_uncommitted,
        totals.frames_dropped,
        totals.rejected
    );
}

#[test]
fn lossy_reordering_partitioned_medium_keeps_every_streams_invariant() {
    let mut totals = Totals::default();
    for seed in 0..1_000 {
        run_schedule(seed, false, &mut totals);
    }
    print_totals("no crashes", &totals);
    assert!(totals.scout_tasks_delivered * 2 > totals.scout_tasks_sent, "most scout tasks arrive in time");
    assert!(totals.rejected.get(&RejectReason::Unauthenticated.to_string()).copied().unwrap_or(0) > 0);
    assert!(totals.rejected.get(&RejectReason::Duplicate.to_string()).copied().unwrap_or(0) > 0);
}

#[test]
fn vehicles_crashing_and_restarting_from_durable_state_keep_every_streams_invariant() {
    let mut totals = Totals::default();
    for seed in 1_000..2_000 {
        run_schedule(seed, true, &mut totals);
    }
    print_totals("with crashes", &totals);
    assert!(totals.crashes_lost_uncommitted > 0, "some crashes hit uncommitted sends");
}

/// A map backlog builds up during an outage; victims found afterwards are queued behind
/// it. When the link returns (under a bandwidth cap, so the backlog takes seconds to
/// drain) the victims arrive first.
#[test]
fn victims_overtake_an_obstacle_backlog_when_it_drains() {
    const BACKLOG: u64 = 300;
    for seed in 0..40 {
        let lossy = seed % 2 == 1;
        let config = SimConfig {
            vehicles: vec![SEARCH, UGV],
            medium: MediumConfig {
                loss: if lossy { 0.05 } else { 0.0 },
                duplicate: 0.0,
                corrupt: 0.0,
                delay_min_us: 1_000,
                delay_max_us: 5_000,
                stall: 0.0,
                stall_max_us: 0,
            },
            delivery: Sim::capped(delivery(), 20_000),
            scout_task_lifetime_us: LIFETIME_US,
            commit_latency_max_us: 2_000,
        };
        let mut sim = Sim::new(seed, config);
        sim.partitions.push((0, 1_000_000, SEARCH, UGV));
        sim.run_until(10_000);
        for n in 0..BACKLOG {
            sim.send(SEARCH, UGV, messages::obstacle(SEARCH, n));
        }
        sim.run_until(500_000);
        for n in 0..5 {
            sim.send(SEARCH, UGV, messages::victim(SEARCH, n));
        }
        while !settled(&sim) {
            assert!(sim.now < 60_000_000, "seed {seed}: backlog not drained\n{}", report(&sim));
            let next = sim.now + 100_000;
            sim.run_until(next);
        }
        check(&sim).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let order: Vec<Stream> = sim.got.iter().map(|g| g.id.stream).collect();
        let last_victim = order.iter().rposition(|s| *s == Stream::Victims).expect("victims delivered");
        let obstacles_before = order[..last_victim].iter().filter(|s| **s == Stream::Map).count();
        // Without loss only the frames already in flight when the link returned can come
        // first; with loss, a lost victim waits one resend timeout more.
        let bound = if lossy { 4 * delivery().window } else { delivery().window };
        assert!(
            obstacles_before < bound,
            "seed {seed}: {obstacles_before} of {BACKLOG} obstacles came before the last victim (bound {bound})"
        );
        let drained_at = sim.got.iter().map(|g| g.at).max().unwrap_or(0);
        assert!(drained_at > 2_000_000, "seed {seed}: the cap should make the backlog take seconds");
    }
}

//! Valid wire messages, distinguishable by a number.

use glide_messages::wire::{
    Heartbeat, ObjectClass, ObservedArea, ObstacleClass, ObstacleReport, RecoveryReason, RecoveryRequest, ScoutTask,
    VehicleMode, VehicleState, VictimDetection,
};
use glide_messages::{Meta, Point2, Pose2, VehicleId, WireMessage};

fn meta(source: VehicleId, n: u64) -> Meta {
    Meta { source, boot_epoch: 1_700_000_000, seq: n, stamp_us: 1_700_000_000_000_000 + n }
}

fn square(n: u64) -> Vec<Point2> {
    let x = n as f64;
    vec![Point2::new(x, 0.0), Point2::new(x + 1.0, 0.0), Point2::new(x + 1.0, 1.0), Point2::new(x, 1.0)]
}

pub fn victim(source: VehicleId, n: u64) -> WireMessage {
    WireMessage::VictimDetection(VictimDetection {
        meta: meta(source, n),
        position: Point2::new(10.0 + n as f64, -20.5),
        uncertainty_m: 1.5,
        class: ObjectClass::Person,
        confidence: 0.9,
        hits: 3,
    })
}

pub fn obstacle(source: VehicleId, n: u64) -> WireMessage {
    WireMessage::ObstacleReport(ObstacleReport {
        meta: meta(source, n),
        footprint: square(n),
        class: ObstacleClass::Rubble,
        confidence: 0.8,
    })
}

pub fn observed(source: VehicleId, n: u64) -> WireMessage {
    WireMessage::ObservedArea(ObservedArea { meta: meta(source, n), footprint: square(n) })
}

pub fn vehicle_state(source: VehicleId, n: u64) -> WireMessage {
    WireMessage::VehicleState(VehicleState {
        meta: meta(source, n),
        pose: Pose2 { x: n as f64, y: 2.0, heading_rad: 0.5 },
        altitude_m: 15.0,
        velocity_mps: [1.0, 0.0, 0.0],
        mode: VehicleMode::Autonomous,
    })
}

pub fn heartbeat(source: VehicleId, n: u64) -> WireMessage {
    WireMessage::Heartbeat(Heartbeat {
        meta: meta(source, n),
        uptime_s: n as u32,
        actors_running: 9,
        actors_total: 9,
        safe_state: false,
    })
}

pub fn scout_task(source: VehicleId, scout: VehicleId, n: u64) -> WireMessage {
    WireMessage::ScoutTask(ScoutTask {
        meta: meta(source, n),
        scout,
        target: Point2::new(n as f64, 15.0),
        altitude_m: 15.0,
        lead_offset_m: 15.0,
    })
}

pub fn recovery(source: VehicleId, n: u64) -> WireMessage {
    WireMessage::RecoveryRequest(RecoveryRequest {
        meta: meta(source, n),
        reason: RecoveryReason::Immobilised,
        pose: Pose2 { x: n as f64, y: 0.0, heading_rad: 0.0 },
    })
}

//! Geolocation reports as the messages the link carries.

use glide_messages::wire::{
    Meta, ObjectClass, ObservedArea, ObstacleReport, VictimDetection, WireMessage, MAX_POLYGON_VERTICES,
};

use crate::geolocator::GeoReport;

/// The wire message of `report`, headed by `meta` (sender, boot, sequence, capture time in
/// UTC).
pub fn to_wire(report: &GeoReport, meta: Meta) -> WireMessage {
    match report {
        GeoReport::Victim { position, uncertainty_m, confidence, hits, .. } => {
            WireMessage::VictimDetection(VictimDetection {
                meta,
                position: *position,
                uncertainty_m: *uncertainty_m as f32,
                class: ObjectClass::Person,
                confidence: *confidence,
                hits: *hits,
            })
        }
        GeoReport::Obstacle { footprint, class, confidence, .. } => WireMessage::ObstacleReport(ObstacleReport {
            meta,
            footprint: footprint.iter().copied().take(MAX_POLYGON_VERTICES).collect(),
            class: *class,
            confidence: *confidence,
        }),
        GeoReport::Observed { footprint, .. } => WireMessage::ObservedArea(ObservedArea {
            meta,
            footprint: footprint.iter().copied().take(MAX_POLYGON_VERTICES).collect(),
        }),
    }
}

/// The capture time of `report`, microseconds of the vehicle's clock.
pub fn capture_us(report: &GeoReport) -> u64 {
    match report {
        GeoReport::Victim { capture_us, .. }
        | GeoReport::Obstacle { capture_us, .. }
        | GeoReport::Observed { capture_us, .. } => *capture_us,
    }
}

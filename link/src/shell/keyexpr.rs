//! The link's Zenoh key expressions: `glide/<fleet>/<vehicle>/<kind>`.
//!
//! Every frame of the link (data and control, sealed) for vehicle `V` is put on
//! `glide/<fleet>/V/link`, and each vehicle subscribes to its own key alone: a vehicle only
//! receives what is addressed to it, Zenoh routes nothing else to it, and the frame's
//! authenticated header says who sent it (the key says nothing that is trusted).

/// The `kind` of the link's frames.
pub const LINK_KIND: &str = "link";

/// The key expression of `kind` messages addressed to `vehicle` in fleet `fleet`.
pub fn key_of(fleet: &str, vehicle: &str, kind: &str) -> String {
    format!("glide/{fleet}/{vehicle}/{kind}")
}

/// The key the link's frames for `vehicle` are put on.
pub fn frames_for(fleet: &str, vehicle: &str) -> String {
    key_of(fleet, vehicle, LINK_KIND)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vehicles_frames_have_a_key_of_their_own() {
        assert_eq!(frames_for("glide", "ugv"), "glide/glide/ugv/link");
        assert_ne!(frames_for("glide", "ugv"), frames_for("glide", "uav-search"));
        assert!(zenoh::key_expr::KeyExpr::new(frames_for("glide", "uav-scout")).is_ok());
    }
}

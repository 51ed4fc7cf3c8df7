//! How a delivery between two cores behaves when the receiver falls behind.

/// The kind of an edge of a role's data flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Edge {
    /// Conflating: only the newest value matters (poses, planning windows, the actuator's
    /// command). A receiver that falls behind may skip to the newest.
    Latest,
    /// FIFO: every message matters, in order (plans, victims, arrivals, recovery steps).
    Event,
}

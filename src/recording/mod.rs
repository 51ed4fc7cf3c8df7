//! The flight recording of a vehicle: which channels it has and what each record writes,
//! for the lock-step mission (`glide sim --mcap`) and the live vehicle (`glide run`) alike.
//!
//! * [`writer`]: encoding onto a recorder (a file directly, or a live vehicle's queue), and
//!   the log-time base.
//! * [`views`]: the views every vehicle has (pose, transform, GNSS fix, log, commands).
//! * [`ugv`]: the UGV's core-input channels and its own views.
//! * [`live`]: a live vehicle's recorder: the taps in its actor shells, the supervisor's
//!   events, the `recorder` child.
//! * [`geolocation`]: a UAV's geolocation core-input channels.
//! * [`camera`]: a UAV's camera view, from the camera service on the recorder's own thread.
//! * [`link`]: a UAV's messages to the fleet as log lines.

pub(crate) mod camera;
pub(crate) mod geolocation;
pub(crate) mod link;
pub(crate) mod live;
pub(crate) mod ugv;
pub(crate) mod views;
pub(crate) mod writer;

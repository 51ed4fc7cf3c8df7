//! A UAV's recording replayed: its geolocation core built afresh from each recorded setup
//! (the actor's every start) with the `--set` changes, stepped on each recorded frame, its
//! reports compared with the recorded ones. A file that starts after the mission did (a
//! rotated one) starts at its first keyframe: the core takes up the recorded state there,
//! and the frames before it are left out (said on stderr). Every later keyframe is compared
//! with the replayed core's state.

use glide_geolocation::record::{GeoKeyframe, GeoSetup, GeoStep};
use glide_geolocation::{GeoReport, Geolocator};
use glide_recorder::codec;
use glide_recorder::read::Recording;

use super::tolerance::Tolerance;
use super::{apply_setting, same, short, Divergence, Outcome};
use crate::recording::geolocation::{keyframe_topic, setup_topic, step_topic};

/// The UAV role whose geolocation core `recording` holds, if any.
pub(super) fn role_of(recording: &Recording) -> Option<&'static str> {
    ["uav-search", "uav-scout"].into_iter().find(|role| {
        [setup_topic(role), step_topic(role), keyframe_topic(role)].iter().any(|t| recording.channel(t).is_some())
    })
}

/// `setup` with the `--set` changes.
fn changed(mut setup: GeoSetup, settings: &[String]) -> Result<GeoSetup, String> {
    for setting in settings {
        apply_setting(&mut setup, setting).map_err(|e| format!("--set {setting}: {e}"))?;
    }
    Ok(setup)
}

/// Step `role`'s geolocation core on its recorded frames, compare its reports bit for bit
/// or within `tolerance`.
pub(super) fn replay(
    recording: &Recording,
    role: &str,
    settings: &[String],
    tolerance: Option<Tolerance>,
) -> Result<Outcome, String> {
    let setup_ch = recording.channel(&setup_topic(role));
    let (step_ch, keyframe_ch) = (recording.channel(&step_topic(role)), recording.channel(&keyframe_topic(role)));
    let (mut core, mut starts): (Option<Geolocator>, u64) = (None, 0);
    let (mut inputs, mut skipped, mut from_us, mut keyframes) = (0u64, 0u64, None, 0u64);
    for m in &recording.messages {
        if Some(m.channel) == setup_ch {
            let setup: GeoSetup = codec::decode(&m.data).map_err(|e| format!("{}: {e}", setup_topic(role)))?;
            core = Some(changed(setup, settings)?.build());
            starts += 1;
            continue;
        }
        if Some(m.channel) == keyframe_ch {
            let kf: GeoKeyframe = codec::decode(&m.data).map_err(|e| format!("{}: {e}", keyframe_topic(role)))?;
            match &core {
                None => {
                    core = Some(kf.build(&changed(kf.setup.clone(), settings)?));
                    from_us = Some(kf.t_us);
                }
                Some(core) => {
                    if !same(&core.snapshot(), &kf.state, tolerance)? {
                        return Ok(Outcome::StateDiverged {
                            index: inputs,
                            t_us: kf.t_us,
                            node: "geolocation".to_owned(),
                        });
                    }
                    keyframes += 1;
                }
            }
            continue;
        }
        if Some(m.channel) != step_ch {
            continue;
        }
        let Some(core) = core.as_mut() else {
            skipped += 1;
            continue;
        };
        let step: GeoStep =
            codec::decode(&m.data).map_err(|e| format!("{} message {inputs}: {e}", step_topic(role)))?;
        let mut got = Vec::new();
        // A dropped frame reports nothing; what it reports is what is compared.
        let _ = core.step(&step.input, &mut |r| got.push(r));
        if !same(&got, &step.outputs, tolerance)? {
            return Ok(Outcome::Diverged(Divergence {
                index: inputs,
                core: "geolocation".to_owned(),
                t_us: step.t_us,
                input: describe_input(&step),
                expected: describe(&step.outputs),
                got: describe(&got),
                first_difference: None,
            }));
        }
        inputs += 1;
    }
    if core.is_none() {
        return Err(format!("no {} or {} message", setup_topic(role), keyframe_topic(role)));
    }
    if skipped > 0 {
        eprintln!("note: the {skipped} frames before the file's first keyframe are not replayed");
    }
    // The first start is where a replay from the setup begins; every other one restarted.
    let restarts = if from_us.is_some() { starts } else { starts.saturating_sub(1) };
    Ok(Outcome::Identical { inputs, cores: 1, from_us, keyframes, restarts })
}

fn describe_input(step: &GeoStep) -> String {
    let i = &step.input;
    let p = i.pose.position_enu_m;
    short(&format!(
        "frame captured at {:.6} s from ({:.3}, {:.3}, {:.3}), {:.3} m above ground, fix {:?}, boxes {:?}",
        i.capture_us as f64 * 1e-6,
        p.x,
        p.y,
        p.z,
        i.pose.height_above_ground_m,
        i.fix,
        i.boxes
    ))
}

/// Reports for a person: a victim with its position, uncertainty and hits; an obstacle's or
/// the observed ground's corners.
fn describe(reports: &[GeoReport]) -> String {
    if reports.is_empty() {
        return "nothing".to_owned();
    }
    let one = |r: &GeoReport| match r {
        GeoReport::Victim { position, uncertainty_m, hits, .. } => {
            format!("Victim at ({:.3}, {:.3}) ±{uncertainty_m:.3} m, {hits} hits", position.x, position.y)
        }
        GeoReport::Obstacle { footprint, class, .. } => format!("Obstacle {class:?}, {} corners", footprint.len()),
        GeoReport::Observed { footprint, .. } => format!("Observed ground, {} corners", footprint.len()),
    };
    reports.iter().map(one).collect::<Vec<_>>().join("; ")
}

//! The goal searcher's survey under `glide run --simulate`: a uav-search with
//! `[autopilot.mission]` on uploads the survey it generates over its geofence to the
//! simulated PX4, puts it in AUTO.MISSION and arms it; PX4 flies the airframe through the
//! items, and `glide status` shows the current item advancing until the survey is flown.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod support;
use support::{run_simulated, status};

/// Liveness deadline for the real process: generous, never a speed assertion (the survey
/// below is about 80 m of flight, some 20 s at 5 m/s).
const DEADLINE: Duration = Duration::from_secs(120);

fn config(dir: &Path) -> PathBuf {
    let port = support::free_port();
    let prefix = format!("glide/mission-{}/uav-search", std::process::id());
    let path = dir.join("uav-search.toml");
    // A 30 × 30 m fence around the start, the airframe hovering at the survey's 10 m: with
    // the default 90° camera, a 20 m footprint, 16 m spacing, 2 m inside the fence: a
    // take-off and two 26 m transects, five items.
    std::fs::write(
        &path,
        format!(
            "[vehicle]\nname = \"uav-search\"\n\n[supervisor]\nruntime_dir = \"{}\"\n\n\
             [autopilot]\nconnection = \"udpin:127.0.0.1:{port}\"\n\n\
             [autopilot.offboard]\ngeofence_enu_m = [[35.0, 35.0], [65.0, 35.0], [65.0, 65.0], [35.0, 65.0]]\n\n\
             [autopilot.mission]\nenabled = true\naltitude_m = 10.0\nauto_arm = true\n\n\
             [shm]\nprefix = \"{prefix}\"\n\n\
             [live]\nstart = [50.0, 50.0, 0.0]\nairborne_m = 10.0\n",
            dir.display(),
        ),
    )
    .unwrap();
    path
}

#[test]
fn the_simulated_px4_flies_the_uploaded_survey_item_by_item() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path());
    let log = dir.path().join("glide.log");
    let _glide = run_simulated(&cfg, Some(&log), &[]);
    let end = Instant::now() + DEADLINE;
    let mut currents: Vec<u64> = Vec::new();
    let mission = loop {
        if let Some(s) = status(&cfg) {
            let m = s["panels"]["autopilot"]["mission"].clone();
            currents.extend(m["current"].as_u64());
            if m["state"] == "complete" || m["state"] == "failed" || m["state"] == "released" {
                break m;
            }
        }
        assert!(
            Instant::now() < end,
            "the survey was not flown within {DEADLINE:?}: {:?}\n{}",
            status(&cfg).map(|s| s["panels"]["autopilot"].clone()),
            std::fs::read_to_string(&log).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(mission["state"], "complete", "{mission}");
    assert_eq!((&mission["items"], &mission["uploaded"], &mission["reached"]), (&5.into(), &5.into(), &4.into()));
    currents.dedup();
    assert!(currents.windows(2).all(|w| w[0] < w[1]), "the current item only advances: {currents:?}");
    assert!(currents.len() >= 3 && currents.last() == Some(&4), "seen advancing through the items: {currents:?}");
    let panel = &status(&cfg).unwrap()["panels"]["autopilot"];
    assert_eq!((&panel["flight_mode"], &panel["armed"]), (&"AUTO.MISSION".into(), &true.into()), "{panel}");
}

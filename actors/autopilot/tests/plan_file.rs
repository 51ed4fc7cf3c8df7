//! A QGroundControl plan file (`fixtures/survey.plan`: a take-off, a speed change, one
//! survey with the items QGroundControl generated for it, a return to launch, an inclusion
//! geofence) read into the mission the bridge uploads; and what is refused, by where it is.

use std::path::PathBuf;

use glide_autopilot::geodesy::FleetDatum;
use glide_autopilot::mavlink_common::{MavCmd, MavFrame};
use glide_autopilot::mission::build::{from_plan, MissionError};
use glide_autopilot::mission::plan::{ItemPath, Plan, PlanError};
use glide_autopilot::mission::{self, MissionConfig};
use glide_messages::{Area, Point2};
use glide_params::Datum;
use serde_json::{json, Value};

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/survey.plan")
}

fn fixture_json() -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture()).unwrap()).unwrap()
}

fn datum() -> FleetDatum {
    FleetDatum::new(&Datum::default())
}

fn cfg() -> MissionConfig {
    MissionConfig { enabled: true, plan: Some(fixture()), ..Default::default() }
}

fn build(plan: &Value, fence: Option<&Area>) -> Result<glide_autopilot::Mission, MissionError> {
    let plan = Plan::parse(&plan.to_string()).map_err(|error| MissionError::Plan { path: "x.plan".into(), error })?;
    from_plan(&plan, &cfg(), fence, &datum())
}

#[test]
fn the_fixture_becomes_its_items_in_order_survey_expanded() {
    let plan = Plan::load(&fixture()).unwrap();
    let commands: Vec<u16> = plan.items.iter().map(|i| i.command).collect();
    assert_eq!(commands, [22, 178, 206, 16, 16, 16, 16, 206, 20]);
    assert_eq!(plan.items[3].at, ItemPath { index: 2, generated: Some(1) });
    assert_eq!(plan.items[8].at.to_string(), "mission.items[3]");
    assert_eq!(plan.items[0].params[3], None, "null stays null");
    assert_eq!(plan.fence.as_ref().map(Vec::len), Some(4));

    // No fence of the vehicle's own: the plan's is the one checked.
    let m = mission::load(&cfg(), None, 1.0, &Datum::default()).unwrap();
    assert_eq!(m.count(), 9);
    let items = m.items();
    assert_eq!(items[0].command, MavCmd::MAV_CMD_NAV_TAKEOFF);
    assert!(items[0].params[3].is_nan());
    assert_eq!((items[3].x, items[3].y, items[3].z), (328_803_000, -1_172_338_000, 15.0));
    assert_eq!(items[3].frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT);
    // Commands without a position keep their frame and carry params 5 and 6 as integers.
    assert_eq!((items[1].command, items[1].frame), (MavCmd::MAV_CMD_DO_CHANGE_SPEED, MavFrame::MAV_FRAME_MISSION));
    assert_eq!(items[1].params, [1.0, 5.0, -1.0, 0.0]);
    assert_eq!(items[8].command, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH);
    // The survey is the last navigation item before the return.
    assert_eq!(m.last_nav_seq(), 8);
}

#[test]
fn an_unknown_complex_type_and_an_unknown_item_type_name_their_index() {
    let mut plan = fixture_json();
    plan["mission"]["items"][2]["complexItemType"] = json!("CorridorScan");
    match build(&plan, None) {
        Err(MissionError::Plan { error: PlanError::UnsupportedComplexItem { index, kind }, .. }) => {
            assert_eq!((index, kind.as_str()), (2, "CorridorScan"));
        }
        other => panic!("{other:?}"),
    }
    let mut plan = fixture_json();
    plan["mission"]["items"][1]["type"] = json!("FancyItem");
    let e = build(&plan, None).unwrap_err();
    assert!(e.to_string().contains("mission.items[1]: item type `FancyItem`"), "{e}");
    let mut plan = fixture_json();
    plan["mission"]["items"][2]["TransectStyleComplexItem"]["Items"][4]["type"] = json!("ComplexItem");
    let e = build(&plan, None).unwrap_err();
    assert!(e.to_string().contains("mission.items[2].TransectStyleComplexItem.Items[4]"), "{e}");
    let mut plan = fixture_json();
    plan["mission"]["items"][0]["params"][4] = json!("north");
    let e = build(&plan, None).unwrap_err();
    assert!(e.to_string().contains("`mission.items[0].params[4]`"), "{e}");
}

#[test]
fn positions_outside_a_fence_altitudes_outside_the_band_and_unchecked_frames_are_refused() {
    // A waypoint of the survey moved 200 m north: outside the plan's fence.
    let mut plan = fixture_json();
    plan["mission"]["items"][2]["TransectStyleComplexItem"]["Items"][2]["params"][4] = json!(32.8821);
    let e = build(&plan, None).unwrap_err();
    assert!(
        matches!(&e, MissionError::OutsideFence { at, fence: "the plan's geofence", .. }
        if at == "item 4 (mission.items[2].TransectStyleComplexItem.Items[2])"),
        "{e}"
    );
    // Inside the plan's fence but outside the vehicle's.
    let small = Area::rectangle(Point2::new(-20.0, -20.0), Point2::new(60.0, 40.0)).unwrap();
    let e = build(&fixture_json(), Some(&small)).unwrap_err();
    assert!(matches!(&e, MissionError::OutsideFence { fence: "the geofence", .. }), "{e}");
    // Above max_altitude_m (30 m).
    let mut plan = fixture_json();
    plan["mission"]["items"][0]["params"][6] = json!(80);
    assert!(matches!(build(&plan, None), Err(MissionError::Altitude { altitude_m, .. }) if altitude_m == 80.0));
    // An AMSL altitude cannot be checked against the band.
    let mut plan = fixture_json();
    plan["mission"]["items"][0]["frame"] = json!(0);
    assert!(matches!(build(&plan, None), Err(MissionError::Frame { frame: 0, .. })));
    // A waypoint without its latitude.
    let mut plan = fixture_json();
    plan["mission"]["items"][2]["TransectStyleComplexItem"]["Items"][1]["params"][4] = Value::Null;
    assert!(matches!(build(&plan, None), Err(MissionError::Position { .. })));
    // A command the dialect does not know.
    let mut plan = fixture_json();
    plan["mission"]["items"][1]["command"] = json!(31999);
    assert!(matches!(build(&plan, None), Err(MissionError::UnknownCommand { command: 31999, .. })));
    // No fence anywhere: refused rather than flown unchecked.
    let mut plan = fixture_json();
    plan["geoFence"]["polygons"] = json!([]);
    assert_eq!(build(&plan, None), Err(MissionError::NoFence));
}

//! QGroundControl `.plan` files: the mission items and the geofence a plan carries.
//!
//! A plan is JSON with `fileType: "Plan"`; `mission.items` holds `SimpleItem`s (a MAVLink
//! command, its frame and seven parameters, latitude, longitude and altitude in 5–7) and
//! `ComplexItem`s, of which only surveys (`complexItemType: "survey"`) are flown, through the
//! items QGroundControl generated for them (`TransectStyleComplexItem.Items`). The
//! geofence is at most one inclusion polygon of `geoFence.polygons`. Anything else is refused
//! with where it is, never skipped: a plan is flown as written or not at all.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::Value;

/// Largest plan file read, bytes.
pub const MAX_PLAN_BYTES: u64 = 16 << 20;

/// Where an item is in the plan file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ItemPath {
    /// Its index in `mission.items`.
    pub index: usize,
    /// For an item a survey generated, its index in the survey's `Items`.
    pub generated: Option<usize>,
}

impl fmt::Display for ItemPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "mission.items[{}]", self.index)?;
        match self.generated {
            Some(j) => write!(f, ".TransectStyleComplexItem.Items[{j}]"),
            None => Ok(()),
        }
    }
}

/// One MAVLink mission item as the plan writes it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanItem {
    /// Where it is in the file.
    pub at: ItemPath,
    /// MAV_CMD number.
    pub command: u16,
    /// MAV_FRAME number.
    pub frame: u8,
    /// Parameters 1–7 (`null` in the file: `None`); 5–7 are latitude, longitude (degrees)
    /// and altitude (metres) for the commands that have a position.
    pub params: [Option<f64>; 7],
    /// Continue to the next item when this one is done.
    pub autocontinue: bool,
}

/// What a plan file holds that the vehicle flies.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    /// The mission items in flight order, survey items expanded.
    pub items: Vec<PlanItem>,
    /// The inclusion geofence, `[latitude, longitude]` degrees, if the plan has one.
    pub fence: Option<Vec<[f64; 2]>>,
}

/// Why a plan file is not flown.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The file cannot be read.
    #[error("cannot read {}: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Not JSON.
    #[error("not JSON: {0}")]
    Syntax(String),
    /// JSON, but a key is missing or has the wrong type.
    #[error("`{path}`: {message}")]
    Shape {
        /// Where, as a key path (`mission.items[2].params[4]`).
        path: String,
        /// What is wrong there.
        message: String,
    },
    /// Another kind of QGroundControl file.
    #[error("`fileType` is `{0}`, not `Plan`")]
    NotAPlan(String),
    /// An item that is neither a `SimpleItem` nor a `ComplexItem`.
    #[error("{at}: item type `{kind}` is not supported (only SimpleItem and survey ComplexItems)")]
    UnknownItemType {
        /// Where.
        at: ItemPath,
        /// Its `type`.
        kind: String,
    },
    /// A complex item other than a survey.
    #[error("mission.items[{index}]: complex item type `{kind}` is not supported (only `survey`)")]
    UnsupportedComplexItem {
        /// Its index in `mission.items`.
        index: usize,
        /// Its `complexItemType`.
        kind: String,
    },
    /// A geofence the vehicle cannot honour as written.
    #[error("`{key}`: {why}")]
    Fence {
        /// Where.
        key: String,
        /// Why.
        why: String,
    },
}

#[derive(Deserialize)]
struct Head {
    #[serde(rename = "fileType")]
    file_type: String,
}

#[derive(Deserialize)]
struct Body {
    mission: MissionSection,
    #[serde(rename = "geoFence", default)]
    geo_fence: GeoFence,
}

#[derive(Deserialize)]
struct MissionSection {
    items: Vec<Value>,
}

#[derive(Deserialize, Default)]
struct GeoFence {
    #[serde(default)]
    polygons: Vec<FencePolygon>,
    #[serde(default)]
    circles: Vec<Value>,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
struct FencePolygon {
    #[serde(default = "yes")]
    inclusion: bool,
    polygon: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
struct SimpleItem {
    command: u16,
    frame: u8,
    params: [Option<f64>; 7],
    #[serde(rename = "autoContinue", default = "yes")]
    auto_continue: bool,
}

#[derive(Deserialize)]
struct ComplexItem {
    #[serde(rename = "complexItemType")]
    kind: String,
}

#[derive(Deserialize)]
struct Survey {
    #[serde(rename = "TransectStyleComplexItem")]
    transect: Transect,
}

#[derive(Deserialize)]
struct Transect {
    #[serde(rename = "Items")]
    items: Vec<Value>,
}

/// Deserialize `value` (found at `prefix`), naming the key path of what does not fit.
fn typed<T: DeserializeOwned>(value: &Value, prefix: &str) -> Result<T, PlanError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let inner = e.path().to_string();
        let path = match (prefix.is_empty(), inner.as_str()) {
            (true, _) => inner,
            (false, ".") => prefix.to_owned(),
            (false, rest) if rest.starts_with('[') => format!("{prefix}{rest}"),
            (false, rest) => format!("{prefix}.{rest}"),
        };
        PlanError::Shape { path, message: e.into_inner().to_string() }
    })
}

fn item_type(value: &Value) -> &str {
    value.get("type").and_then(Value::as_str).unwrap_or("(none)")
}

fn simple(value: &Value, at: ItemPath) -> Result<PlanItem, PlanError> {
    let s: SimpleItem = typed(value, &at.to_string())?;
    Ok(PlanItem { at, command: s.command, frame: s.frame, params: s.params, autocontinue: s.auto_continue })
}

impl Plan {
    /// Read and parse the plan file at `path`.
    pub fn load(path: &Path) -> Result<Self, PlanError> {
        let read = |e: &dyn fmt::Display| PlanError::Read { path: path.to_path_buf(), message: e.to_string() };
        let len = std::fs::metadata(path).map_err(|e| read(&e))?.len();
        if len > MAX_PLAN_BYTES {
            return Err(read(&format!("{len} bytes, more than the {MAX_PLAN_BYTES} a plan may have")));
        }
        let text = std::fs::read_to_string(path).map_err(|e| read(&e))?;
        Self::parse(&text)
    }

    /// Parse a plan file's text.
    pub fn parse(text: &str) -> Result<Self, PlanError> {
        let root: Value = serde_json::from_str(text).map_err(|e| PlanError::Syntax(e.to_string()))?;
        let head: Head = typed(&root, "")?;
        if head.file_type != "Plan" {
            return Err(PlanError::NotAPlan(head.file_type));
        }
        let body: Body = typed(&root, "")?;
        let mut items = Vec::new();
        for (index, value) in body.mission.items.iter().enumerate() {
            let at = ItemPath { index, generated: None };
            match item_type(value) {
                "SimpleItem" => items.push(simple(value, at)?),
                "ComplexItem" => {
                    let complex: ComplexItem = typed(value, &at.to_string())?;
                    if complex.kind != "survey" {
                        return Err(PlanError::UnsupportedComplexItem { index, kind: complex.kind });
                    }
                    let survey: Survey = typed(value, &at.to_string())?;
                    for (j, sub) in survey.transect.items.iter().enumerate() {
                        let at = ItemPath { index, generated: Some(j) };
                        match item_type(sub) {
                            "SimpleItem" => items.push(simple(sub, at)?),
                            kind => return Err(PlanError::UnknownItemType { at, kind: kind.to_owned() }),
                        }
                    }
                }
                kind => return Err(PlanError::UnknownItemType { at, kind: kind.to_owned() }),
            }
        }
        Ok(Self { items, fence: fence(&body.geo_fence)? })
    }
}

fn fence(g: &GeoFence) -> Result<Option<Vec<[f64; 2]>>, PlanError> {
    if !g.circles.is_empty() {
        return Err(PlanError::Fence {
            key: "geoFence.circles".into(),
            why: "circular fences are not supported".into(),
        });
    }
    let mut inclusion = None;
    for (i, p) in g.polygons.iter().enumerate() {
        let key = format!("geoFence.polygons[{i}]");
        let why = if !p.inclusion {
            "exclusion polygons are not supported"
        } else if inclusion.is_some() {
            "only one inclusion polygon is supported"
        } else if let Some(k) = p.polygon.iter().position(|v| !valid_lat_lon(*v)) {
            return Err(PlanError::Fence {
                key: format!("{key}.polygon[{k}]"),
                why: "not a latitude, longitude in degrees".into(),
            });
        } else {
            inclusion = Some(p.polygon.clone());
            continue;
        };
        return Err(PlanError::Fence { key, why: why.into() });
    }
    Ok(inclusion)
}

/// Whether `[latitude, longitude]` is a finite point on the globe.
pub fn valid_lat_lon(v: [f64; 2]) -> bool {
    (-90.0..=90.0).contains(&v[0]) && (-180.0..=180.0).contains(&v[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn plan(items: &str, fence: &str) -> String {
        format!(r#"{{"fileType": "Plan", "version": 1, "mission": {{"items": [{items}]}}, "geoFence": {fence}}}"#)
    }

    const WAYPOINT: &str =
        r#"{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 2, 0, null, 32.88, -117.23, 15]}"#;

    #[test]
    fn malformed_json_names_the_key_path() {
        assert!(matches!(Plan::parse("{"), Err(PlanError::Syntax(_))));
        let bad =
            plan(r#"{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, 0, "north", 0, 15]}"#, "{}");
        match Plan::parse(&bad) {
            Err(PlanError::Shape { path, .. }) => assert_eq!(path, "mission.items[0].params[4]"),
            other => panic!("{other:?}"),
        }
        let short = plan(r#"{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0]}"#, "{}");
        assert!(matches!(Plan::parse(&short), Err(PlanError::Shape { path, .. }) if path == "mission.items[0].params"));
        let nested = plan(
            r#"{"type": "ComplexItem", "complexItemType": "survey", "TransectStyleComplexItem": {"Items": [{"type": "SimpleItem", "frame": 3, "params": [0,0,0,0,0,0,0]}]}}"#,
            "{}",
        );
        match Plan::parse(&nested) {
            Err(PlanError::Shape { path, message }) => {
                assert_eq!(path, "mission.items[0].TransectStyleComplexItem.Items[0]");
                assert!(message.contains("command"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        let other_file = r#"{"fileType": "GeoFence", "version": 1}"#;
        assert_eq!(Plan::parse(other_file), Err(PlanError::NotAPlan("GeoFence".into())));
        assert!(matches!(Plan::parse(r#"{"fileType": "Plan"}"#), Err(PlanError::Shape { .. })));
    }

    #[test]
    fn fences_other_than_one_inclusion_polygon_are_refused_by_key() {
        let square = "[[32.88, -117.23], [32.89, -117.23], [32.89, -117.22]]";
        let one = format!(r#"{{"polygons": [{{"inclusion": true, "polygon": {square}}}], "circles": []}}"#);
        assert_eq!(Plan::parse(&plan(WAYPOINT, &one)).unwrap().fence.unwrap().len(), 3);
        let two = format!(r#"{{"polygons": [{{"polygon": {square}}}, {{"polygon": {square}}}]}}"#);
        let e = Plan::parse(&plan(WAYPOINT, &two)).unwrap_err();
        assert!(matches!(&e, PlanError::Fence { key, .. } if key == "geoFence.polygons[1]"), "{e}");
        let excl = format!(r#"{{"polygons": [{{"inclusion": false, "polygon": {square}}}]}}"#);
        assert!(Plan::parse(&plan(WAYPOINT, &excl)).unwrap_err().to_string().contains("exclusion"));
        let circle = r#"{"circles": [{"circle": {"center": [32.88, -117.23], "radius": 10}, "inclusion": true}]}"#;
        assert!(
            matches!(Plan::parse(&plan(WAYPOINT, circle)), Err(PlanError::Fence { key, .. }) if key == "geoFence.circles")
        );
        let off = r#"{"polygons": [{"polygon": [[32.88, -117.23], [95.0, -117.23], [32.89, -117.22]]}]}"#;
        assert!(
            matches!(Plan::parse(&plan(WAYPOINT, off)), Err(PlanError::Fence { key, .. }) if key == "geoFence.polygons[0].polygon[1]")
        );
    }

    /// JSON-ish text: fragments of plan files, shuffled and cut.
    fn jsonish() -> impl Strategy<Value = String> {
        let token = prop::sample::select(vec![
            "{",
            "}",
            "[",
            "]",
            ",",
            ":",
            "\"fileType\"",
            "\"Plan\"",
            "\"mission\"",
            "\"items\"",
            "\"type\"",
            "\"SimpleItem\"",
            "\"ComplexItem\"",
            "\"complexItemType\"",
            "\"survey\"",
            "\"TransectStyleComplexItem\"",
            "\"Items\"",
            "\"params\"",
            "\"command\"",
            "\"frame\"",
            "\"geoFence\"",
            "\"polygons\"",
            "\"polygon\"",
            "\"inclusion\"",
            "\"circles\"",
            "null",
            "true",
            "16",
            "-1",
            "1e400",
            "3.5",
            "\"x\"",
            "65536",
        ]);
        let soup = prop::collection::vec(token, 0..80).prop_map(|t| t.concat());
        let valid = Just(plan(WAYPOINT, "{}"));
        let cut = (valid, any::<prop::sample::Index>(), any::<u8>()).prop_map(|(s, at, b)| {
            let mut bytes = s.into_bytes();
            let i = at.index(bytes.len());
            bytes[i] = b;
            String::from_utf8_lossy(&bytes).into_owned()
        });
        prop_oneof![soup, cut, any::<String>()]
    }

    proptest! {
        #[test]
        fn never_panics_on_jsonish_input(text in jsonish()) {
            let _ = Plan::parse(&text);
        }
    }
}

//! What a model class means to a vehicle: the class map from the config, by class name.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// What a detection is, to this vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Label {
    /// A person to rescue (the goal-searching UAV).
    Victim,
    /// Something the ground vehicle cannot drive through (the terrain scout).
    Obstacle,
}

/// The goal searcher's default: VisDrone's `pedestrian` and `people` are victims.
pub fn victim_classes() -> BTreeMap<String, Label> {
    ["pedestrian", "people"].into_iter().map(|n| (n.to_string(), Label::Victim)).collect()
}

/// The scout's default: VisDrone's vehicles, bicycles and people are non-traversable.
pub fn obstacle_classes() -> BTreeMap<String, Label> {
    ["car", "van", "truck", "bus", "tricycle", "awning-tricycle", "motor", "bicycle", "pedestrian", "people"]
        .into_iter()
        .map(|n| (n.to_string(), Label::Obstacle))
        .collect()
}

/// Model class index → label.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClassMap {
    labels: Vec<Option<Label>>,
}

impl ClassMap {
    /// The map of a model with class `names` under `by_name`. Names the model lacks are
    /// returned as the second value (for the operator's log: a map written for another model).
    pub fn new(names: &[String], by_name: &BTreeMap<String, Label>) -> (Self, Vec<String>) {
        let labels = names.iter().map(|n| by_name.get(n).copied()).collect();
        let missing = by_name.keys().filter(|k| !names.contains(k)).cloned().collect();
        (Self { labels }, missing)
    }

    /// The label of model class `class`, if it has one.
    pub fn label(&self, class: u16) -> Option<Label> {
        self.labels.get(usize::from(class)).copied().flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_map_by_name() {
        let names: Vec<String> =
            ["pedestrian", "people", "bicycle", "car", "tree"].into_iter().map(String::from).collect();
        let (victims, missing) = ClassMap::new(&names, &victim_classes());
        assert!(missing.is_empty());
        assert_eq!(victims.label(0), Some(Label::Victim));
        assert_eq!(victims.label(3), None);
        assert_eq!(victims.label(99), None);
        let (scout, missing) = ClassMap::new(&names, &obstacle_classes());
        assert_eq!(scout.label(3), Some(Label::Obstacle));
        assert_eq!(scout.label(4), None, "unnamed classes are ignored");
        assert!(missing.contains(&"truck".to_string()));
    }
}

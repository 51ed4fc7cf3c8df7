//! Simulated worlds: the TOML world-file format (config/worlds/README.md), its validation,
//! and the in-memory [`World`] the simulator steps.

use std::path::Path;

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::Area;
use glide_params::{self as config, ConfigError, Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::geometry::{self, Aabb};

/// Largest world side, metres (the simulator rasterises the world at 0.5 m).
pub const MAX_WORLD_EXTENT_M: f64 = 2000.0;

/// Most vertices a world-file polygon may have.
pub const MAX_WORLD_POLYGON_VERTICES: usize = 256;

/// A world file as written (see config/worlds/README.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// A name for summaries and pictures.
    pub name: String,
    /// ENU extent `[east, north]`, metres; the origin is the south-west corner.
    pub bounds_m: [f64; 2],
    /// Where the ground vehicle starts.
    pub start: StartEntry,
    /// The victims, known at mission start.
    #[serde(default)]
    pub victims: Vec<VictimEntry>,
    /// Non-traversable obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleEntry>,
    /// The operating area the ground vehicle must not leave, `[[x, y], ...]` in metres (a
    /// simple polygon, either winding); the bounds when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area: Option<Vec<[f64; 2]>>,
}

/// The `[start]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartEntry {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// ENU heading, degrees: 0 = east, 90 = north.
    pub heading_deg: f64,
}

/// A `[[victims]]` entry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VictimEntry {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
}

/// An `[[obstacles]]` entry: a rotated rectangle (`center`, `size`, `yaw_deg`) or a
/// counter-clockwise `polygon`, never both.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleEntry {
    /// Rectangle centre `[x, y]`, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 2]>,
    /// Rectangle `[length along yaw, width]`, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 2]>,
    /// Rectangle yaw, degrees ENU (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<f64>,
    /// Polygon vertices `[[x, y], ...]`, counter-clockwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon: Option<Vec<[f64; 2]>>,
}

impl ObstacleEntry {
    /// A rotated rectangle entry.
    pub fn rectangle(center: Point2, length: f64, width: f64, yaw_deg: f64) -> Self {
        Self { center: Some([center.x, center.y]), size: Some([length, width]), yaw_deg: Some(yaw_deg), polygon: None }
    }

    /// The obstacle as a counter-clockwise ring, or what is wrong with the entry.
    pub fn ring(&self) -> Result<Vec<Point2>, String> {
        match (&self.polygon, self.center, self.size) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                Err("give either `polygon` or `center`/`size`/`yaw_deg`, not both".into())
            }
            (Some(_), None, None) if self.yaw_deg.is_some() => Err("`yaw_deg` belongs to a rectangle".into()),
            (Some(vs), None, None) => polygon_ring(vs),
            (None, Some(c), Some(s)) => {
                let yaw = self.yaw_deg.unwrap_or(0.0);
                if !(c.iter().chain(s.iter()).all(|v| v.is_finite()) && yaw.is_finite()) {
                    return Err("rectangle values must be finite".into());
                }
                if s[0] <= 0.0 || s[1] <= 0.0 {
                    return Err(format!("`size` {s:?} must be positive"));
                }
                Ok(geometry::rectangle(Point2::new(c[0], c[1]), s[0], s[1], yaw.to_radians()))
            }
            (None, Some(_), None) => Err("a rectangle needs `size`".into()),
            (None, None, Some(_)) => Err("a rectangle needs `center`".into()),
            (None, None, None) => Err("an obstacle needs `polygon` or `center` and `size`".into()),
        }
    }
}

fn polygon_ring(vs: &[[f64; 2]]) -> Result<Vec<Point2>, String> {
    if vs.len() < 3 {
        return Err(format!("a polygon needs at least 3 vertices, got {}", vs.len()));
    }
    if vs.len() > MAX_WORLD_POLYGON_VERTICES {
        return Err(format!("a polygon may have at most {MAX_WORLD_POLYGON_VERTICES} vertices, got {}", vs.len()));
    }
    if !vs.iter().flatten().all(|v| v.is_finite()) {
        return Err("polygon vertices must be finite".into());
    }
    let ring: Vec<Point2> = vs.iter().map(|v| Point2::new(v[0], v[1])).collect();
    if let Some((i, j)) = geometry::self_intersection(&ring) {
        return Err(format!("the polygon intersects itself (edge {i} crosses edge {j})"));
    }
    let area2 = geometry::signed_area2(&ring);
    if area2 == 0.0 {
        return Err("the polygon has no area".into());
    }
    if area2 < 0.0 {
        return Err("the polygon is clockwise; list its vertices counter-clockwise".into());
    }
    Ok(ring)
}

impl Validate for WorldFile {
    fn validate(&self, v: &mut Validator) {
        v.check("name", !self.name.trim().is_empty(), "must not be empty");
        let [w, h] = self.bounds_m;
        let bounds_ok =
            w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 && w <= MAX_WORLD_EXTENT_M && h <= MAX_WORLD_EXTENT_M;
        v.check(
            "bounds_m",
            bounds_ok,
            format!("{:?} must be two positive extents up to {MAX_WORLD_EXTENT_M} m", self.bounds_m),
        );
        let inside =
            |x: f64, y: f64| x.is_finite() && y.is_finite() && (0.0..=w).contains(&x) && (0.0..=h).contains(&y);
        let rings: Vec<Option<Vec<Point2>>> = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| match o.ring() {
                Ok(r) => Some(r),
                Err(m) => {
                    v.fail(&format!("obstacles[{i}]"), m);
                    None
                }
            })
            .collect();
        let inside_obstacle =
            |p: Point2| rings.iter().position(|r| r.as_ref().is_some_and(|r| geometry::contains(r, p)));
        let area = match &self.area {
            Some(vs) => match Area::new(vs.iter().map(|v| Point2::new(v[0], v[1])).collect()) {
                Ok(a) => Some(a),
                Err(e) => {
                    v.fail("area", e.to_string());
                    None
                }
            },
            None => None,
        };
        let s = self.start;
        if area.as_ref().is_some_and(|a| !a.contains(Point2::new(s.x, s.y))) {
            v.fail("start", format!("({}, {}) lies outside the area", s.x, s.y));
        }
        if !s.heading_deg.is_finite() {
            v.fail("start.heading_deg", "must be finite".into());
        }
        if !inside(s.x, s.y) {
            v.fail("start", format!("({}, {}) is out of bounds {:?}", s.x, s.y, self.bounds_m));
        } else if let Some(i) = inside_obstacle(Point2::new(s.x, s.y)) {
            v.fail("start", format!("({}, {}) lies inside obstacles[{i}]", s.x, s.y));
        }
        v.check("victims", !self.victims.is_empty(), "a world needs at least one victim");
        for (k, victim) in self.victims.iter().enumerate() {
            if !inside(victim.x, victim.y) {
                v.fail(
                    &format!("victims[{k}]"),
                    format!("({}, {}) is out of bounds {:?}", victim.x, victim.y, self.bounds_m),
                );
            } else if let Some(i) = inside_obstacle(Point2::new(victim.x, victim.y)) {
                v.fail(&format!("victims[{k}]"), format!("({}, {}) lies inside obstacles[{i}]", victim.x, victim.y));
            }
        }
    }
}

/// The area of a world without its own: its bounds.
///
/// # Panics
/// If the bounds are not positive and finite (validated worlds' are).
pub fn bounds_area(bounds_m: [f64; 2]) -> Area {
    Area::rectangle(Point2::new(0.0, 0.0), Point2::new(bounds_m[0], bounds_m[1])).expect("positive bounds")
}

/// Why a world could not be loaded: the file, the entry (key path) and line, and what is
/// wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid world: {0}")]
pub struct WorldError(#[from] pub ConfigError);

/// A validated world, obstacles as counter-clockwise rings.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// Name.
    pub name: String,
    /// ENU extent, metres.
    pub bounds_m: [f64; 2],
    /// Nominal start pose (the mission may perturb it).
    pub start: Pose2,
    /// Victim positions.
    pub victims: Vec<Point2>,
    /// Obstacle rings.
    pub obstacles: Vec<Vec<Point2>>,
    /// Bounding box of each obstacle, for quick rejection.
    pub obstacle_boxes: Vec<Aabb>,
    /// The operating area (the bounds unless the file gives one).
    pub area: Area,
}

impl World {
    /// Read and validate a world file.
    pub fn load(path: &Path) -> Result<World, WorldError> {
        let file: WorldFile = config::load_toml(path)?;
        Ok(World::from_file(&file))
    }

    /// Parse and validate world-file text (`path` names it in errors).
    pub fn parse(path: &Path, src: &str) -> Result<World, WorldError> {
        let file: WorldFile = config::parse_toml(path, src)?;
        Ok(World::from_file(&file))
    }

    /// Build from an already validated file.
    ///
    /// # Panics
    /// If `file` has an invalid obstacle (validate it first: [`World::load`] and
    /// [`World::parse`] do).
    pub fn from_file(file: &WorldFile) -> World {
        let obstacles: Vec<Vec<Point2>> =
            file.obstacles.iter().map(|o| o.ring().expect("validated world has valid obstacles")).collect();
        let area = match &file.area {
            Some(vs) => Area::new(vs.iter().map(|v| Point2::new(v[0], v[1])).collect()).expect("validated area"),
            None => bounds_area(file.bounds_m),
        };
        World {
            area,
            name: file.name.clone(),
            bounds_m: file.bounds_m,
            start: Pose2::new(file.start.x, file.start.y, file.start.heading_deg.to_radians()),
            victims: file.victims.iter().map(|v| Point2::new(v.x, v.y)).collect(),
            obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
            obstacles,
        }
    }

    /// The world as a file (polygons written as polygons).
    pub fn to_file(&self) -> WorldFile {
        WorldFile {
            name: self.name.clone(),
            bounds_m: self.bounds_m,
            start: StartEntry { x: self.start.x, y: self.start.y, heading_deg: self.start.heading_rad.to_degrees() },
            victims: self.victims.iter().map(|v| VictimEntry { x: v.x, y: v.y }).collect(),
            obstacles: self
                .obstacles
                .iter()
                .map(|o| ObstacleEntry { polygon: Some(o.iter().map(|p| [p.x, p.y]).collect()), ..Default::default() })
                .collect(),
            area: (self.area != bounds_area(self.bounds_m))
                .then(|| self.area.vertices().iter().map(|p| [p.x, p.y]).collect()),
        }
    }

    /// Whether every corner of `shape` lies inside the operating area.
    pub fn inside_area(&self, shape: &[Point2]) -> bool {
        shape.iter().all(|p| self.area.contains(*p))
    }

    /// True when the polygon `shape` touches an obstacle.
    pub fn collides(&self, shape: &[Point2]) -> bool {
        let b = Aabb::of(shape);
        self.obstacles
            .iter()
            .zip(&self.obstacle_boxes)
            .any(|(o, ob)| ob.overlaps(&b) && geometry::polygons_intersect(o, shape))
    }

    /// Distance from `p` to the nearest obstacle (0 inside one; infinity with none).
    pub fn clearance(&self, p: Point2) -> f64 {
        self.obstacles.iter().map(|o| geometry::region_distance(o, p)).fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "u-corridor"
bounds_m = [150.0, 150.0]
[start]
x = 75.0
y = 140.0
heading_deg = -90.0
[[victims]]
x = 75.0
y = 15.0
[[obstacles]]
center = [75.0, 75.0]
size = [30.0, 2.0]
yaw_deg = 0.0
[[obstacles]]
polygon = [[10.0, 10.0], [20.0, 10.0], [15.0, 18.0]]
"#;

    fn err(src: &str) -> String {
        World::parse(Path::new("bad.toml"), src).unwrap_err().to_string()
    }

    #[test]
    fn the_format_example_parses() {
        let w = World::parse(Path::new("w.toml"), GOOD).unwrap();
        assert_eq!(w.name, "u-corridor");
        assert_eq!(w.obstacles.len(), 2);
        assert_eq!(w.obstacles[0].len(), 4);
        assert!((w.start.heading_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(w.collides(&geometry::rectangle(Point2::new(80.0, 75.5), 1.0, 1.0, 0.0)));
        assert!(!w.collides(&geometry::rectangle(Point2::new(80.0, 80.0), 1.0, 1.0, 0.0)));
    }

    #[test]
    fn missing_start_names_the_file_and_key() {
        let src = GOOD.replace("[start]\nx = 75.0\ny = 140.0\nheading_deg = -90.0\n", "");
        let e = err(&src);
        assert!(e.contains("bad.toml") && e.contains("start"), "{e}");
    }

    #[test]
    fn an_area_is_the_bounds_unless_given_and_a_bad_one_is_named() {
        let w = World::parse(Path::new("w.toml"), GOOD).unwrap();
        assert_eq!(w.area, bounds_area([150.0, 150.0]));
        assert_eq!(w.to_file().area, None);
        let with = GOOD.replace(
            "bounds_m = [150.0, 150.0]\n",
            "bounds_m = [150.0, 150.0]\narea = [[0.0, 0.0], [100.0, 0.0], [100.0, 150.0], [0.0, 150.0]]\n",
        );
        let w = World::parse(Path::new("w.toml"), &with).unwrap();
        assert!(w.area.contains(Point2::new(99.0, 10.0)) && !w.area.contains(Point2::new(101.0, 10.0)));
        assert_eq!(World::from_file(&w.to_file()), w, "a world with its own area writes it");
        let bowtie = GOOD.replace(
            "bounds_m = [150.0, 150.0]\n",
            "bounds_m = [150.0, 150.0]\narea = [[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]]\n",
        );
        let e = err(&bowtie);
        assert!(e.contains("`area`") && e.contains("intersects itself"), "{e}");
        let small = GOOD.replace(
            "bounds_m = [150.0, 150.0]\n",
            "bounds_m = [150.0, 150.0]\narea = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]\n",
        );
        let e = err(&small);
        assert!(e.contains("`start`") && e.contains("outside the area"), "{e}");
    }

    #[test]
    fn start_out_of_bounds() {
        let e = err(&GOOD.replace("y = 140.0", "y = 160.0"));
        assert!(e.contains("`start`") && e.contains("out of bounds"), "{e}");
    }

    #[test]
    fn victim_inside_an_obstacle() {
        let e = err(&GOOD.replace("y = 15.0", "y = 75.0"));
        assert!(e.contains("`victims[0]`") && e.contains("inside obstacles[0]"), "{e}");
    }

    #[test]
    fn self_intersecting_polygon() {
        let e = err(&GOOD
            .replace("[[10.0, 10.0], [20.0, 10.0], [15.0, 18.0]]", "[[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]]"));
        assert!(e.contains("`obstacles[1]`") && e.contains("intersects itself"), "{e}");
    }

    #[test]
    fn clockwise_polygon_and_mixed_shapes_and_bad_sizes() {
        let e =
            err(&GOOD
                .replace("[[10.0, 10.0], [20.0, 10.0], [15.0, 18.0]]", "[[10.0, 10.0], [15.0, 18.0], [20.0, 10.0]]"));
        assert!(e.contains("clockwise"), "{e}");
        let e = err(&GOOD.replace("yaw_deg = 0.0", "yaw_deg = 0.0\npolygon = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]"));
        assert!(e.contains("`obstacles[0]`") && e.contains("not both"), "{e}");
        let e = err(&GOOD.replace("size = [30.0, 2.0]", "size = [30.0, -2.0]"));
        assert!(e.contains("`obstacles[0]`") && e.contains("positive"), "{e}");
    }

    #[test]
    fn no_victims_unknown_keys_and_syntax() {
        let e = err(&GOOD.replace("[[victims]]\nx = 75.0\ny = 15.0\n", ""));
        assert!(e.contains("`victims`") && e.contains("at least one"), "{e}");
        let e = err(&GOOD.replace("name = \"u-corridor\"", "name = \"u\"\ncolour = 3"));
        assert!(e.contains("unknown field"), "{e}");
        let e = err("name = ");
        assert!(e.contains("bad.toml"), "{e}");
    }

    #[test]
    fn round_trips_through_the_file_form() {
        let w = World::parse(Path::new("w.toml"), GOOD).unwrap();
        let text = toml::to_string(&w.to_file()).unwrap();
        let back = World::parse(Path::new("w2.toml"), &text).unwrap();
        assert_eq!(back.obstacles.len(), w.obstacles.len());
        for (a, b) in back.obstacles.iter().zip(&w.obstacles) {
            for (p, q) in a.iter().zip(b) {
                assert!(p.distance(*q) < 1e-9);
            }
        }
    }
}

//! The picture of a run, as the paper's Figure 4: the true obstacles, the map as the ground
//! vehicle knew it at the end, the UGV's and the scout's trajectories, start and victims.
//! Plain SVG text (no fonts to install: labels use the viewer's generic sans-serif).

use std::fmt::Write as _;

use glide_messages::geometry::Point2;
use glide_messages::grid::CellState;

use crate::World;

/// What the picture shows besides the world.
#[derive(Debug, Clone, Default)]
pub struct Picture<'a> {
    /// Title line.
    pub title: String,
    /// The known map: `(cells, width, height, resolution_m)` row-major from the world's
    /// south-west corner, [`CellState`] codes.
    pub known: Option<(&'a [u8], usize, usize, f64)>,
    /// The ground vehicle's path.
    pub ugv: &'a [Point2],
    /// The scout's ground track.
    pub scout: &'a [Point2],
    /// Where the vehicle stopped, if it failed: drawn as a cross.
    pub failure_at: Option<Point2>,
}

/// Pixels per metre.
const SCALE: f64 = 5.0;
const MARGIN: f64 = 20.0;

/// A world drawn to scale: world metres (y up) to picture pixels (y down), with a title line
/// above and a legend line below.
pub(crate) struct Canvas {
    /// The world's extent, metres.
    bounds_m: [f64; 2],
    /// Picture width, pixels.
    pub(crate) width: f64,
    /// Picture height, pixels.
    pub(crate) height: f64,
}

impl Canvas {
    /// The canvas of `world`.
    pub(crate) fn new(world: &World) -> Canvas {
        let [w, h] = world.bounds_m;
        Canvas { bounds_m: world.bounds_m, width: w * SCALE + 2.0 * MARGIN, height: h * SCALE + 2.0 * MARGIN + 40.0 }
    }

    /// World (x, y) to pixels.
    pub(crate) fn px(&self, p: Point2) -> (f64, f64) {
        (MARGIN + p.x * SCALE, MARGIN + 30.0 + (self.bounds_m[1] - p.y) * SCALE)
    }

    /// The document's opening, the white background, the title and the world's extent.
    pub(crate) fn open(&self, s: &mut String, title: &str) {
        let (pw, ph) = (self.width, self.height);
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.0}" height="{ph:.0}" viewBox="0 0 {pw:.0} {ph:.0}">"#
        );
        let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
        let _ = writeln!(
            s,
            r##"<text x="{MARGIN}" y="20" font-family="sans-serif" font-size="14" fill="#222">{}</text>"##,
            escape(title)
        );
        let [w, h] = self.bounds_m;
        let (ox, oy) = self.px(Point2::new(0.0, h));
        let _ = writeln!(
            s,
            r##"<rect x="{ox:.1}" y="{oy:.1}" width="{:.1}" height="{:.1}" fill="#f4f4f4" stroke="#999"/>"##,
            w * SCALE,
            h * SCALE
        );
    }

    /// The true obstacles, outlined.
    pub(crate) fn obstacles(&self, s: &mut String, world: &World) {
        for ring in &world.obstacles {
            let _ = writeln!(
                s,
                r##"<polygon points="{}" fill="none" stroke="#333" stroke-width="1.5"/>"##,
                self.points(ring)
            );
        }
    }

    /// A track as a polyline (nothing for fewer than two points).
    pub(crate) fn track(&self, s: &mut String, track: &[Point2], colour: &str, width: f64, dash: &str) {
        if track.len() > 1 {
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="{width}" stroke-dasharray="{dash}"/>"#,
                self.points(track)
            );
        }
    }

    /// The start (a green dot) and the victims (purple rings).
    pub(crate) fn markers(&self, s: &mut String, start: Point2, victims: &[Point2]) {
        let (sx, sy) = self.px(start);
        let _ = writeln!(s, r##"<circle cx="{sx:.1}" cy="{sy:.1}" r="5" fill="#27ae60"/>"##);
        for v in victims {
            let (vx, vy) = self.px(*v);
            let _ = writeln!(
                s,
                r##"<circle cx="{vx:.1}" cy="{vy:.1}" r="6" fill="none" stroke="#8e44ad" stroke-width="2.5"/>"##
            );
        }
    }

    /// A cross where a vehicle stopped.
    pub(crate) fn cross(&self, s: &mut String, at: Point2, colour: &str) {
        let (x, y) = self.px(at);
        let _ = writeln!(
            s,
            r#"<path d="M{} {} L{} {} M{} {} L{} {}" stroke="{colour}" stroke-width="3"/>"#,
            x - 7.0,
            y - 7.0,
            x + 7.0,
            y + 7.0,
            x - 7.0,
            y + 7.0,
            x + 7.0,
            y - 7.0
        );
    }

    /// The legend line at the bottom, `(colour, label)` swatches `spacing` pixels apart, and
    /// the document's end.
    pub(crate) fn close(&self, s: &mut String, legend: &[(&str, &str)], spacing: f64) {
        let ly = self.height - 8.0;
        for (i, (colour, label)) in legend.iter().enumerate() {
            let x = MARGIN + i as f64 * spacing;
            let _ = writeln!(
                s,
                r##"<rect x="{x}" y="{}" width="12" height="12" fill="{colour}"/><text x="{}" y="{ly}" font-family="sans-serif" font-size="12" fill="#222">{}</text>"##,
                ly - 10.0,
                x + 16.0,
                escape(label)
            );
        }
        s.push_str("</svg>\n");
    }

    fn points(&self, pts: &[Point2]) -> String {
        let pts: Vec<String> = pts.iter().map(|p| self.px(*p)).map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
        pts.join(" ")
    }
}

/// Render `world` and `pic` as an SVG document.
pub fn render(world: &World, pic: &Picture<'_>) -> String {
    let canvas = Canvas::new(world);
    let mut s = String::with_capacity(64 * 1024);
    canvas.open(&mut s, &pic.title);
    if let Some((cells, cw, ch, res)) = pic.known {
        for (state, colour) in [(CellState::Free, "#dfeedd"), (CellState::Occupied, "#e8a33d")] {
            let _ = write!(s, r#"<g fill="{colour}" shape-rendering="crispEdges">"#);
            for row in 0..ch {
                let mut col = 0;
                while col < cw {
                    if cells[row * cw + col] != state as u8 {
                        col += 1;
                        continue;
                    }
                    let start = col;
                    while col < cw && cells[row * cw + col] == state as u8 {
                        col += 1;
                    }
                    let (x, y) = canvas.px(Point2::new(start as f64 * res, (row + 1) as f64 * res));
                    let _ = write!(
                        s,
                        r#"<rect x="{x:.1}" y="{y:.1}" width="{:.1}" height="{:.1}"/>"#,
                        (col - start) as f64 * res * SCALE,
                        res * SCALE
                    );
                }
            }
            let _ = writeln!(s, "</g>");
        }
    }
    canvas.obstacles(&mut s, world);
    canvas.track(&mut s, pic.scout, "#2b7bd6", 1.5, "6,4");
    canvas.track(&mut s, pic.ugv, "#c0392b", 2.5, "none");
    canvas.markers(&mut s, world.start.position(), &world.victims);
    if let Some(f) = pic.failure_at {
        canvas.cross(&mut s, f, "#000");
    }
    canvas.close(
        &mut s,
        &[
            ("#c0392b", "ground vehicle"),
            ("#2b7bd6", "terrain scout"),
            ("#e8a33d", "known occupied"),
            ("#dfeedd", "known free"),
            ("#333", "true obstacles"),
        ],
        140.0,
    );
    s
}

/// A fleet mission as `glide fleet` draws it: the ground vehicle's, the scout's and the
/// searcher's tracks over the true obstacles, and where the fleet put each victim.
pub struct FleetPicture<'a> {
    /// Title line.
    pub title: String,
    /// The ground vehicle's path.
    pub ugv: &'a [Point2],
    /// The scout's ground track.
    pub scout: &'a [Point2],
    /// The goal searcher's ground track (its survey).
    pub search: &'a [Point2],
    /// Where the fleet's detections put the victims: drawn as crosses.
    pub detections: &'a [Point2],
}

/// Render a fleet mission on `world` as an SVG document.
pub fn render_fleet(world: &World, pic: &FleetPicture<'_>) -> String {
    let canvas = Canvas::new(world);
    let mut s = String::with_capacity(64 * 1024);
    canvas.open(&mut s, &pic.title);
    canvas.obstacles(&mut s, world);
    canvas.track(&mut s, pic.search, "#27ae60", 1.2, "2,3");
    canvas.track(&mut s, pic.scout, "#2b7bd6", 1.5, "6,4");
    canvas.track(&mut s, pic.ugv, "#c0392b", 2.5, "none");
    canvas.markers(&mut s, world.start.position(), &world.victims);
    for d in pic.detections {
        canvas.cross(&mut s, *d, "#8e44ad");
    }
    canvas.close(
        &mut s,
        &[
            ("#c0392b", "ground vehicle"),
            ("#2b7bd6", "terrain scout"),
            ("#27ae60", "goal searcher"),
            ("#8e44ad", "detections"),
            ("#333", "true obstacles"),
        ],
        140.0,
    );
    s
}

/// `t` with the characters XML reserves in text escaped.
pub(crate) fn escape(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{rectangle, Aabb};
    use glide_messages::geometry::Pose2;

    #[test]
    fn renders_a_well_formed_document() {
        let obstacles = vec![rectangle(Point2::new(10.0, 10.0), 4.0, 1.0, 0.0)];
        let world = World {
            name: "t".into(),
            bounds_m: [20.0, 20.0],
            start: Pose2::new(1.0, 1.0, 0.0),
            victims: vec![Point2::new(18.0, 18.0)],
            obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
            area: crate::world::bounds_area([20.0, 20.0]),
            obstacles,
        };
        let cells = vec![1u8, 1, 2, 0];
        let track = [Point2::new(1.0, 1.0), Point2::new(5.0, 5.0)];
        let svg = render(
            &world,
            &Picture {
                title: "a <test>".into(),
                known: Some((&cells, 2, 2, 10.0)),
                ugv: &track,
                scout: &track,
                failure_at: None,
            },
        );
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("a &lt;test&gt;"));
        assert_eq!(svg.matches("<polygon").count(), 1);
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.contains("#e8a33d"), "occupied cells drawn");
    }
}

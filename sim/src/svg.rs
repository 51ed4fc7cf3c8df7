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

/// Render `world` and `pic` as an SVG document.
pub fn render(world: &World, pic: &Picture<'_>) -> String {
    let [w, h] = world.bounds_m;
    let (pw, ph) = (w * SCALE + 2.0 * MARGIN, h * SCALE + 2.0 * MARGIN + 40.0);
    // World (x, y) → pixels, y up.
    let px = |p: Point2| (MARGIN + p.x * SCALE, MARGIN + 30.0 + (h - p.y) * SCALE);
    let mut s = String::with_capacity(64 * 1024);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.0}" height="{ph:.0}" viewBox="0 0 {pw:.0} {ph:.0}">"#
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    let _ = writeln!(
        s,
        r##"<text x="{MARGIN}" y="20" font-family="sans-serif" font-size="14" fill="#222">{}</text>"##,
        escape(&pic.title)
    );
    let (ox, oy) = px(Point2::new(0.0, h));
    let _ = writeln!(
        s,
        r##"<rect x="{ox:.1}" y="{oy:.1}" width="{:.1}" height="{:.1}" fill="#f4f4f4" stroke="#999"/>"##,
        w * SCALE,
        h * SCALE
    );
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
                    let (x, y) = px(Point2::new(start as f64 * res, (row + 1) as f64 * res));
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
    for ring in &world.obstacles {
        let pts: Vec<String> = ring.iter().map(|p| px(*p)).map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
        let _ = writeln!(s, r##"<polygon points="{}" fill="none" stroke="#333" stroke-width="1.5"/>"##, pts.join(" "));
    }
    for (track, colour, width, dash) in [(pic.scout, "#2b7bd6", 1.5, "6,4"), (pic.ugv, "#c0392b", 2.5, "none")] {
        if track.len() > 1 {
            let pts: Vec<String> = track.iter().map(|p| px(*p)).map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="{width}" stroke-dasharray="{dash}"/>"#,
                pts.join(" ")
            );
        }
    }
    let (sx, sy) = px(world.start.position());
    let _ = writeln!(s, r##"<circle cx="{sx:.1}" cy="{sy:.1}" r="5" fill="#27ae60"/>"##);
    for v in &world.victims {
        let (vx, vy) = px(*v);
        let _ = writeln!(
            s,
            r##"<circle cx="{vx:.1}" cy="{vy:.1}" r="6" fill="none" stroke="#8e44ad" stroke-width="2.5"/>"##
        );
    }
    if let Some(f) = pic.failure_at {
        let (x, y) = px(f);
        let _ = writeln!(
            s,
            r##"<path d="M{} {} L{} {} M{} {} L{} {}" stroke="#000" stroke-width="3"/>"##,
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
    let ly = ph - 8.0;
    let legend = [
        ("#c0392b", "ground vehicle"),
        ("#2b7bd6", "terrain scout"),
        ("#e8a33d", "known occupied"),
        ("#dfeedd", "known free"),
        ("#333", "true obstacles"),
    ];
    for (i, (colour, label)) in legend.iter().enumerate() {
        let x = MARGIN + i as f64 * 140.0;
        let _ = writeln!(
            s,
            r##"<rect x="{x}" y="{}" width="12" height="12" fill="{colour}"/><text x="{}" y="{ly}" font-family="sans-serif" font-size="12" fill="#222">{label}</text>"##,
            ly - 10.0,
            x + 16.0
        );
    }
    s.push_str("</svg>\n");
    s
}

fn escape(t: &str) -> String {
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

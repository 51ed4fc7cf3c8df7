//! A table as grouped bars, one group per cell: above, the success rate with its Wilson 95 %
//! interval; below, the mean distance of the successful trials; in each, our bar beside the
//! paper's.

use std::fmt::Write as _;

use crate::paper::PaperCell;
use crate::svg::escape;

/// One cell of a table, as the chart shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// The cell's label under its bars (e.g. `hard 1.0 GLIDE`).
    pub label: String,
    /// Our success rate, percent.
    pub success_pct: f64,
    /// Its Wilson 95 % interval, percent.
    pub success_ci95_pct: [f64; 2],
    /// Our mean distance of the successful trials, metres (NaN: no bar).
    pub distance_m: f64,
    /// The paper's figures, when it has the cell.
    pub paper: Option<PaperCell>,
}

/// Our bars' colour.
pub const OURS: &str = "#2b6cb0";
/// The paper's bars' colour.
pub const PAPER: &str = "#b0b0b0";

const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const PANEL_H: f64 = 220.0;
const GAP_H: f64 = 50.0;
const LABELS_H: f64 = 120.0;
const MIN_GROUP_W: f64 = 44.0;
const MIN_WIDTH: f64 = 760.0;

/// The chart as an SVG document: `title`'s first line as the heading, its further lines
/// below it smaller. Each bar is a `rect` of class `bar ours` or `bar paper`, each interval a
/// `path` of class `ci`.
pub fn render(title: &str, groups: &[BarGroup]) -> String {
    let n = groups.len().max(1) as f64;
    let width = (LEFT + RIGHT + MIN_GROUP_W * n).max(MIN_WIDTH);
    let group_w = (width - LEFT - RIGHT) / n;
    let bar_w = (group_w * 0.36).min(40.0);
    let lines: Vec<&str> = title.lines().collect();
    let legend_y = 22.0 + 18.0 * lines.len() as f64;
    let top = legend_y + 30.0;
    let height = top + 2.0 * PANEL_H + GAP_H + LABELS_H;
    let mut s = String::with_capacity(16 * 1024);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}">"#
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    for (i, line) in lines.iter().enumerate() {
        let (y, size) = (22.0 + 18.0 * i as f64, if i == 0 { 15 } else { 12 });
        let _ = writeln!(
            s,
            r##"<text x="16" y="{y}" font-family="sans-serif" font-size="{size}" fill="#222">{}</text>"##,
            escape(line)
        );
    }
    legend(&mut s, legend_y);
    let max_distance = groups
        .iter()
        .flat_map(|g| [g.distance_m, g.paper.map_or(f64::NAN, |p| p.distance_m)])
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    let distance_step = nice_step(max_distance / 4.0);
    let distance_top = (max_distance / distance_step).ceil().max(1.0) * distance_step;
    let success = Panel { top, max: 100.0, step: 25.0, name: "success %", bar_w };
    let distance =
        Panel { top: top + PANEL_H + GAP_H, max: distance_top, step: distance_step, name: "distance m", bar_w };
    for panel in [&success, &distance] {
        panel.axes(&mut s, width);
    }
    for (i, g) in groups.iter().enumerate() {
        let x0 = LEFT + group_w * i as f64 + (group_w - 2.0 * bar_w) / 2.0;
        let paper = g.paper;
        success.bar(&mut s, x0, g.success_pct, "ours", OURS);
        success.bar(&mut s, x0 + bar_w, paper.map_or(f64::NAN, |p| p.success_pct), "paper", PAPER);
        success.interval(&mut s, x0 + bar_w / 2.0, g.success_ci95_pct);
        distance.bar(&mut s, x0, g.distance_m, "ours", OURS);
        distance.bar(&mut s, x0 + bar_w, paper.map_or(f64::NAN, |p| p.distance_m), "paper", PAPER);
        if !g.distance_m.is_finite() {
            // No successful trial: no distance to show.
            let (x, y) = (x0 + bar_w / 2.0, distance.y(0.0) - 6.0);
            let _ = writeln!(
                s,
                r##"<text x="{x:.1}" y="{y:.1}" font-family="sans-serif" font-size="10" text-anchor="middle" fill="{OURS}" transform="rotate(-90 {x:.1} {y:.1})">none</text>"##
            );
        }
        let (lx, ly) = (x0 + bar_w, distance.y(0.0) + 12.0);
        let _ = writeln!(
            s,
            r##"<text x="{lx:.1}" y="{ly:.1}" font-family="sans-serif" font-size="11" fill="#222" text-anchor="end" transform="rotate(-50 {lx:.1} {ly:.1})">{}</text>"##,
            escape(&g.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// One of the two panels: its vertical scale and axes.
struct Panel {
    top: f64,
    max: f64,
    step: f64,
    name: &'static str,
    bar_w: f64,
}

impl Panel {
    fn y(&self, v: f64) -> f64 {
        self.top + PANEL_H * (1.0 - (v / self.max).clamp(0.0, 1.0))
    }

    fn axes(&self, s: &mut String, width: f64) {
        let mut v = 0.0;
        while v <= self.max + 1e-9 {
            let y = self.y(v);
            let _ = writeln!(
                s,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e2e2e2"/><text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="11" text-anchor="end" fill="#444">{v}</text>"##,
                width - RIGHT,
                LEFT - 6.0,
                y + 4.0
            );
            v += self.step;
        }
        let (bottom, mid) = (self.y(0.0), self.top + PANEL_H / 2.0);
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{:.1}" x2="{LEFT}" y2="{bottom:.1}" stroke="#444"/><line x1="{LEFT}" y1="{bottom:.1}" x2="{:.1}" y2="{bottom:.1}" stroke="#444"/><text x="16" y="{mid:.1}" font-family="sans-serif" font-size="12" text-anchor="middle" fill="#222" transform="rotate(-90 16 {mid:.1})">{}</text>"##,
            self.top,
            width - RIGHT,
            self.name
        );
    }

    /// A bar from 0 to `v` at `x` (nothing for a missing value, a hairline for 0).
    fn bar(&self, s: &mut String, x: f64, v: f64, class: &str, colour: &str) {
        if !v.is_finite() {
            return;
        }
        // A zero is a hairline, so that it reads as zero rather than as missing.
        let bottom = self.y(0.0);
        let y = self.y(v).min(bottom - 1.0);
        let _ = writeln!(
            s,
            r#"<rect class="bar {class}" x="{x:.1}" y="{y:.1}" width="{:.1}" height="{:.1}" fill="{colour}"><title>{class}: {v:.1}</title></rect>"#,
            self.bar_w - 2.0,
            bottom - y
        );
    }

    /// An interval as an error bar centred at `x`.
    fn interval(&self, s: &mut String, x: f64, [lo, hi]: [f64; 2]) {
        let (y0, y1) = (self.y(lo), self.y(hi));
        let _ = writeln!(
            s,
            r##"<path class="ci" d="M{x:.1} {y0:.1} V{y1:.1} M{:.1} {y0:.1} H{:.1} M{:.1} {y1:.1} H{:.1}" stroke="#111" stroke-width="1.2" fill="none"/>"##,
            x - 4.0,
            x + 4.0,
            x - 4.0,
            x + 4.0
        );
    }
}

fn legend(s: &mut String, y: f64) {
    let x = LEFT;
    let (box_y, mid) = (y - 10.0, y - 4.0);
    let _ = writeln!(
        s,
        r##"<g font-family="sans-serif" font-size="12" fill="#222"><rect x="{x:.1}" y="{box_y:.1}" width="12" height="12" fill="{OURS}"/><text x="{:.1}" y="{y:.1}">ours</text><rect x="{:.1}" y="{box_y:.1}" width="12" height="12" fill="{PAPER}"/><text x="{:.1}" y="{y:.1}">paper</text><path d="M{:.1} {:.1} V{:.1} M{:.1} {:.1} H{:.1} M{:.1} {:.1} H{:.1}" stroke="#111" stroke-width="1.2"/><text x="{:.1}" y="{y:.1}">Wilson 95 % interval of our success rate</text></g>"##,
        x + 16.0,
        x + 70.0,
        x + 86.0,
        x + 150.0,
        mid - 7.0,
        mid + 7.0,
        x + 146.0,
        mid - 7.0,
        x + 154.0,
        x + 146.0,
        mid + 7.0,
        x + 154.0,
        x + 162.0
    );
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 25.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&v| v >= raw).unwrap_or(10.0 * p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(label: &str, distance_m: f64, paper: bool) -> BarGroup {
        BarGroup {
            label: label.into(),
            success_pct: 75.0,
            success_ci95_pct: [40.0, 95.0],
            distance_m,
            paper: paper.then_some(PaperCell { duration_s: 50.0, distance_m: 102.4, success_pct: 100.0 }),
        }
    }

    #[test]
    fn one_bar_per_figure_and_one_interval_per_cell() {
        let groups = [group("a <GT>", 88.0, true), group("b", f64::NAN, true), group("c", 70.0, false)];
        let svg = render("t", &groups);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        // Success: 3 ours, 2 paper; distance: 2 ours (one cell has no success), 2 paper.
        assert_eq!(svg.matches(r#"class="bar ours""#).count(), 5);
        assert_eq!(svg.matches(r#"class="bar paper""#).count(), 4);
        assert_eq!(svg.matches(r#"class="ci""#).count(), 3);
        assert!(svg.contains("a &lt;GT&gt;"));
        // The distance axis reaches past the paper's 102.4 m: 0, 50, 100, 150.
        assert!(svg.contains(">150</text>") && !svg.contains(">200</text>"), "{svg}");
    }

    #[test]
    fn steps_are_round() {
        assert_eq!(nice_step(26.0), 50.0);
        assert_eq!(nice_step(20.0), 20.0);
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(f64::NAN), 25.0);
    }
}

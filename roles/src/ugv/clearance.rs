//! Free straight travel from the vehicle's pose on the planning window: the recovery
//! core's back-off cap (`RecoveryMsg::Clearance`), computed by the wiring at every pose.

use glide_messages::grid::{CellState, GridView};
use glide_messages::{Point2, Pose2};

/// How far straight recovery looks for known obstacles, metres (beyond any back-off).
pub const LOOK_M: f64 = 5.0;

/// Free straight travel (forward, reverse) of the body centred at `pose`, `half_len_m`
/// from its centre to either end, before the centre line meets an occupied cell of
/// `view`, metres (at most [`LOOK_M`]). The window's obstacles are already dilated by the
/// vehicle's half-width plus the localisation margin, so the centre line stands for the
/// whole body's width. Sampled at a quarter cell; a hit counts from its cell's near edge, so
/// the figure errs short. Unknown and off-window cells count as free (as for the planner).
pub fn clearance(view: &GridView<'_>, pose: Pose2, half_len_m: f64) -> (f64, f64) {
    let res = view.geometry.resolution_m;
    let step = res / 4.0;
    let (s, c) = pose.heading_rad.sin_cos();
    let along = (LOOK_M / step).ceil() as i32;
    let mut room = [LOOK_M; 2];
    for (k, sign) in [(0usize, 1.0), (1, -1.0)] {
        for i in 0..=along {
            let d = f64::from(i) * step;
            let a = sign * (half_len_m + d);
            if view.state_at(Point2::new(pose.x + c * a, pose.y + s * a)) == CellState::Occupied {
                room[k] = (d - res).max(0.0);
                break;
            }
        }
    }
    (room[0], room[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::grid::GridGeometry;

    fn window_with_wall_at(x_cell: u32) -> (GridGeometry, Vec<u8>) {
        let g = GridGeometry { origin: Point2::new(0.0, 0.0), resolution_m: 0.5, width: 40, height: 40 };
        let mut cells = vec![CellState::Free as u8; g.len()];
        for y in 0..40 {
            cells[(y * 40 + x_cell) as usize] = CellState::Occupied as u8;
        }
        (g, cells)
    }

    #[test]
    fn a_wall_ahead_limits_forward_travel_only() {
        // Wall cells span x = 15.0 .. 15.5; the body's front is at 10 + 1.8 = 11.8.
        let (g, cells) = window_with_wall_at(30);
        let view = GridView { geometry: g, cells: &cells };
        let (ahead, behind) = clearance(&view, Pose2::new(10.0, 10.0, 0.0), 1.8);
        assert!((15.0 - 11.8 - 0.5 - 0.125..15.0 - 11.8).contains(&ahead), "{ahead}");
        assert_eq!(behind, LOOK_M);
        // Facing away, the same wall is behind.
        let (ahead, behind) = clearance(&view, Pose2::new(10.0, 10.0, std::f64::consts::PI), 1.8);
        assert_eq!(ahead, LOOK_M);
        assert!(behind < 3.2, "{behind}");
    }

    #[test]
    fn touching_a_wall_leaves_no_room() {
        let (g, cells) = window_with_wall_at(24);
        let view = GridView { geometry: g, cells: &cells };
        assert_eq!(clearance(&view, Pose2::new(10.2, 10.0, 0.0), 1.8).0, 0.0);
    }
}

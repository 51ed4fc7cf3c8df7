//! The pairwise shortest-time matrix between the vehicle and the victims.

use glide_messages::grid::GridView;
use glide_messages::Point2;

use crate::field::DistanceField;

/// Why a matrix could not be made from given numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MatrixError {
    /// `between` does not hold `n * n` entries for `n` victims.
    #[error("a matrix for {victims} victims needs {victims}² entries, got {entries}")]
    Shape {
        /// Victims (length of `from_vehicle`).
        victims: usize,
        /// Entries given.
        entries: usize,
    },
    /// A travel time from the vehicle is negative or NaN.
    #[error("travel time from the vehicle to victim {column} is negative or NaN")]
    InvalidStart {
        /// Victim index.
        column: usize,
    },
    /// A travel time between victims is negative or NaN (infinity means unreachable and
    /// is allowed).
    #[error("travel time from victim {row} to victim {column} is negative or NaN")]
    InvalidTime {
        /// From victim.
        row: usize,
        /// To victim.
        column: usize,
    },
}

/// Travel times in seconds: from the vehicle to each victim, and between victims
/// (`between(i, j)`, row = from). Infinity means unreachable.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimeMatrix {
    from_vehicle: Vec<f64>,
    between: Vec<f64>,
}

impl TimeMatrix {
    /// A matrix from explicit numbers (tests, benchmarks, other cost models).
    pub fn new(from_vehicle: Vec<f64>, between: Vec<f64>) -> Result<Self, MatrixError> {
        let n = from_vehicle.len();
        if between.len() != n * n {
            return Err(MatrixError::Shape { victims: n, entries: between.len() });
        }
        let bad = |t: f64| t.is_nan() || t < 0.0;
        if let Some(column) = from_vehicle.iter().position(|&t| bad(t)) {
            return Err(MatrixError::InvalidStart { column });
        }
        if let Some(k) = between.iter().position(|&t| bad(t)) {
            return Err(MatrixError::InvalidTime { row: k / n, column: k % n });
        }
        Ok(Self { from_vehicle, between })
    }

    /// Euclidean travel times at `speed_mps` (no obstacles): a baseline and a test fixture.
    pub fn euclidean(vehicle: Point2, victims: &[Point2], speed_mps: f64) -> Self {
        let from_vehicle = victims.iter().map(|v| vehicle.distance(*v) / speed_mps).collect();
        let between = victims.iter().flat_map(|a| victims.iter().map(move |b| a.distance(*b) / speed_mps)).collect();
        Self { from_vehicle, between }
    }

    /// Number of victims.
    pub fn len(&self) -> usize {
        self.from_vehicle.len()
    }

    /// True when there is no victim.
    pub fn is_empty(&self) -> bool {
        self.from_vehicle.is_empty()
    }

    /// Seconds from the vehicle to victim `i`.
    pub fn from_vehicle(&self, i: usize) -> f64 {
        self.from_vehicle[i]
    }

    /// Seconds from victim `i` to victim `j`.
    pub fn between(&self, i: usize, j: usize) -> f64 {
        self.between[i * self.len() + j]
    }

    /// True when the vehicle can reach victim `i`.
    pub fn reachable(&self, i: usize) -> bool {
        self.from_vehicle[i].is_finite()
    }

    /// The matrix over victims `keep` (in that order), with a leg that reads unreachable
    /// replaced by the way back through the vehicle's position (`i → vehicle → j`): both
    /// ends are reachable from the vehicle and the grid's edges are symmetric, so that path
    /// exists. Used so that the solvers see only finite legs among reachable victims.
    pub fn reachable_subset(&self, keep: &[usize]) -> TimeMatrix {
        let from_vehicle: Vec<f64> = keep.iter().map(|&i| self.from_vehicle[i]).collect();
        let mut between = Vec::with_capacity(keep.len() * keep.len());
        for &i in keep {
            for &j in keep {
                let direct = if i == j { 0.0 } else { self.between(i, j) };
                between.push(direct.min(self.from_vehicle[i] + self.from_vehicle[j]));
            }
        }
        TimeMatrix { from_vehicle, between }
    }
}

/// Builds [`TimeMatrix`]es from the occupancy grid, reusing one [`DistanceField`] per
/// source so that repeated recomputation allocates only when the victim count or the grid
/// size grows.
#[derive(Debug, Clone, Default)]
pub struct MatrixBuilder {
    fields: Vec<DistanceField>,
}

impl MatrixBuilder {
    /// A builder with no buffers yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// One field from the vehicle and one per victim, at `speed_mps` (the vehicle's top
    /// speed). Row `i` of `between` comes from victim `i`'s field.
    pub fn compute(&mut self, grid: &GridView<'_>, vehicle: Point2, victims: &[Point2], speed_mps: f64) -> TimeMatrix {
        let n = victims.len();
        if self.fields.len() < n + 1 {
            self.fields.resize_with(n + 1, DistanceField::new);
        }
        self.fields[0].compute(grid, vehicle, speed_mps);
        let from_vehicle = victims.iter().map(|v| self.fields[0].time_to(*v)).collect();
        let mut between = Vec::with_capacity(n * n);
        for (i, source) in victims.iter().enumerate() {
            let field = &mut self.fields[i + 1];
            field.compute(grid, *source, speed_mps);
            between.extend(victims.iter().enumerate().map(|(j, v)| if i == j { 0.0 } else { field.time_to(*v) }));
        }
        TimeMatrix { from_vehicle, between }
    }

    /// The field of the last computation's source `k` (0 = the vehicle, `i + 1` = victim `i`).
    pub fn field(&self, k: usize) -> Option<&DistanceField> {
        self.fields.get(k)
    }

    /// The ENU path of one leg of the last computation, written into `out` (cleared
    /// first): from the vehicle (`from = None`) or victim `from` to victim `to`, over the
    /// same `grid` and `victims` the computation was given. It is the path whose time the
    /// solvers see: the direct one from `from`'s field, or, when the way back through the
    /// vehicle's position is quicker or the only one (see [`TimeMatrix::reachable_subset`]),
    /// `from → vehicle → to` from the vehicle's field. Returns false, leaving `out` empty,
    /// when the leg is unreachable or an index has no field.
    pub fn leg_path(
        &self,
        grid: &GridView<'_>,
        victims: &[Point2],
        from: Option<usize>,
        to: usize,
        out: &mut Vec<Point2>,
    ) -> bool {
        out.clear();
        let (Some(vehicle), Some(&target)) = (self.fields.first(), victims.get(to)) else { return false };
        let Some(from) = from else { return vehicle.path_to(grid, target, out) };
        let (Some(field), Some(&start)) = (self.fields.get(from + 1), victims.get(from)) else { return false };
        let direct = field.time_to(target);
        let via = vehicle.time_to(start) + vehicle.time_to(target);
        if direct.is_finite() && direct <= via {
            return field.path_to(grid, target, out);
        }
        let mut back = Vec::new();
        if !vehicle.path_to(grid, start, &mut back) || !vehicle.path_to(grid, target, out) {
            out.clear();
            return false;
        }
        // `back` runs vehicle → start; the leg runs start → vehicle → target.
        back.reverse();
        back.pop();
        back.append(out);
        *out = back;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::grid::GridGeometry;

    #[test]
    fn new_checks_shape_and_values() {
        assert!(matches!(TimeMatrix::new(vec![1.0, 2.0], vec![0.0; 3]), Err(MatrixError::Shape { .. })));
        let e = TimeMatrix::new(vec![1.0, 2.0], vec![0.0, 1.0, f64::NAN, 0.0]).unwrap_err();
        assert_eq!(e, MatrixError::InvalidTime { row: 1, column: 0 });
        assert_eq!(TimeMatrix::new(vec![-1.0], vec![0.0]).unwrap_err(), MatrixError::InvalidStart { column: 0 });
        assert!(e.to_string().contains("victim 1 to victim 0"));
        assert!(TimeMatrix::new(vec![f64::INFINITY], vec![0.0]).is_ok());
    }

    #[test]
    fn builder_matches_fields_and_marks_walled_off_victims() {
        let g = GridGeometry { origin: Point2::new(0.0, 0.0), resolution_m: 0.5, width: 40, height: 40 };
        let mut cells = vec![0u8; g.len()];
        // A closed ring of occupied cells around (15 m, 15 m).
        for k in 24..=36 {
            for (x, y) in [(k, 24), (k, 36), (24, k), (36, k)] {
                cells[g.index(x, y)] = 2;
            }
        }
        let view = GridView::new(g, &cells).unwrap();
        let victims = [Point2::new(2.0, 18.0), Point2::new(15.0, 15.0), Point2::new(18.0, 2.0)];
        let m = MatrixBuilder::new().compute(&view, Point2::new(1.0, 1.0), &victims, 2.0);
        assert_eq!(m.len(), 3);
        assert!(m.reachable(0) && !m.reachable(1) && m.reachable(2));
        assert_eq!(m.between(1, 0), f64::INFINITY);
        // Open ground: at least the straight line, at most the octile bound + a cell.
        let straight = victims[0].distance(victims[2]) / 2.0;
        assert!(m.between(0, 2) >= straight - 1e-9 && m.between(0, 2) <= straight * 1.09 + 0.5);
        assert!((m.between(0, 2) - m.between(2, 0)).abs() < 1e-9, "grid edges are symmetric");
        let sub = m.reachable_subset(&[0, 2]);
        assert_eq!(sub.len(), 2);
        assert_eq!(sub.between(0, 1), m.between(0, 2));
    }

    #[test]
    fn reachable_subset_repairs_an_unreachable_leg_through_the_vehicle() {
        let inf = f64::INFINITY;
        let m = TimeMatrix::new(vec![3.0, 4.0], vec![0.0, inf, inf, 0.0]).unwrap();
        let s = m.reachable_subset(&[1, 0]);
        assert_eq!((s.from_vehicle(0), s.between(0, 1), s.between(1, 1)), (4.0, 7.0, 0.0));
    }
}

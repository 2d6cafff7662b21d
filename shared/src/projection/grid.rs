//! The grid warp on top of the pin: N × M points (2–16 each way) over the picture, each where
//! that point of the picture goes within the pinned quadrilateral, the picture between them
//! following a smooth surface through them (Catmull–Rom in both directions: at rest, a grid
//! reproduces the pin exactly, as the spline keeps straight lines straight).

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::{ProjectionError, check_point};

/// The fewest and most points a grid has each way.
pub const GRID_POINTS: std::ops::RangeInclusive<u16> = 2..=16;

/// A grid of `columns` × `rows` points, row by row from the top-left; each is a position in
/// the picture's pinned unit square (at rest, column `i` of `columns` is at x = i / (columns−1)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridWarp {
    /// Points across.
    pub columns: u16,
    /// Points down.
    pub rows: u16,
    /// Each point's `[x, y]` in the pinned square, row by row.
    pub points: Vec<[f32; 2]>,
}

impl GridWarp {
    /// A grid of `columns` × `rows` points at rest (no warp), or why not.
    pub fn at_rest(columns: u16, rows: u16) -> Result<Self, ProjectionError> {
        check_size(columns, rows)?;
        let at = |i: u16, n: u16| f32::from(i) / f32::from(n - 1);
        let points = (0..rows)
            .flat_map(|row| (0..columns).map(move |column| [at(column, columns), at(row, rows)]))
            .collect();
        Ok(Self {
            columns,
            rows,
            points,
        })
    }

    /// Refuses a grid outside 2–16 points each way, one whose points are not as many as it
    /// says, not numbers, far out, or folding a cell over (each cell must stay convex and turn
    /// the same way as the picture).
    pub fn validate(&self) -> Result<(), ProjectionError> {
        check_size(self.columns, self.rows)?;
        let expected = usize::from(self.columns) * usize::from(self.rows);
        if self.points.len() != expected {
            return Err(ProjectionError::GridCount {
                expected,
                found: self.points.len(),
            });
        }
        for (index, point) in self.points.iter().enumerate() {
            check_point(*point).map_err(|why| ProjectionError::GridPoint { index, why })?;
        }
        for row in 0..self.rows - 1 {
            for column in 0..self.columns - 1 {
                let quad = [
                    self.point(column, row),
                    self.point(column + 1, row),
                    self.point(column + 1, row + 1),
                    self.point(column, row + 1),
                ];
                let folds = (0..4).any(|i| {
                    let (a, b, c) = (quad[i], quad[(i + 1) % 4], quad[(i + 2) % 4]);
                    (b - a).perp_dot(c - b) <= 0.0
                });
                if folds {
                    return Err(ProjectionError::GridFolds { column, row });
                }
            }
        }
        Ok(())
    }

    /// Point (`column`, `row`).
    fn point(&self, column: u16, row: u16) -> DVec2 {
        let [x, y] =
            self.points[usize::from(row) * usize::from(self.columns) + usize::from(column)];
        DVec2::new(f64::from(x), f64::from(y))
    }

    /// Point (`column`, `row`) for indices up to one past either edge, there continued in a
    /// straight line from the last two points (p(-1) = 2 p(0) - p(1)).
    fn extended(&self, column: i32, row: i32) -> DVec2 {
        let (c0, c1) = beyond(column, self.columns);
        let (r0, r1) = beyond(row, self.rows);
        let along = |r: u16| match c1 {
            Some(c1) => 2.0 * self.point(c0, r) - self.point(c1, r),
            None => self.point(c0, r),
        };
        match r1 {
            Some(r1) => 2.0 * along(r0) - along(r1),
            None => along(r0),
        }
    }

    /// Where the picture's point `(u, v)` goes within the pinned unit square.
    pub fn map(&self, uv: DVec2) -> DVec2 {
        let scaled = |t: f64, n: u16| {
            let cells = f64::from(n - 1);
            let s = (t * cells).clamp(0.0, cells);
            let cell = s.floor().min(cells - 1.0);
            // `cell` is within 0..=14 here.
            #[expect(clippy::cast_possible_truncation, reason = "a cell index, 0 to 14")]
            (cell as i32, s - cell)
        };
        let (column, fx) = scaled(uv.x, self.columns);
        let (row, fy) = scaled(uv.y, self.rows);
        let mut rows = [DVec2::ZERO; 4];
        for (k, r) in (row - 1..=row + 2).enumerate() {
            let p: [DVec2; 4] = std::array::from_fn(|i| {
                let c = column - 1 + i32::try_from(i).unwrap_or(0);
                self.extended(c, r)
            });
            rows[k] = catmull_rom(p, fx);
        }
        catmull_rom(rows, fy)
    }
}

/// Index `i` of `n` points: itself, or the edge point and its neighbour to continue from
/// where `i` is one past an edge.
fn beyond(i: i32, n: u16) -> (u16, Option<u16>) {
    let last = n - 1;
    match u16::try_from(i) {
        Err(_) => (0, Some(1)),
        Ok(i) if i > last => (last, Some(last - 1)),
        Ok(i) => (i, None),
    }
}

/// The uniform Catmull–Rom spline through `p[1]` (t = 0) and `p[2]` (t = 1).
fn catmull_rom(p: [DVec2; 4], t: f64) -> DVec2 {
    let t2 = t * t;
    let t3 = t2 * t;
    0.5 * (2.0 * p[1]
        + (p[2] - p[0]) * t
        + (2.0 * p[0] - 5.0 * p[1] + 4.0 * p[2] - p[3]) * t2
        + (3.0 * p[1] - p[0] - 3.0 * p[2] + p[3]) * t3)
}

fn check_size(columns: u16, rows: u16) -> Result<(), ProjectionError> {
    if GRID_POINTS.contains(&columns) && GRID_POINTS.contains(&rows) {
        Ok(())
    } else {
        Err(ProjectionError::GridSize { columns, rows })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::CornerPin;

    #[test]
    fn a_grid_at_rest_is_the_pin_itself() {
        let pin = CornerPin {
            corners: [[0.12, 0.05], [0.93, 0.18], [0.81, 0.97], [0.02, 0.78]],
        };
        let h = pin.raster_from_picture();
        for (columns, rows) in [(2, 2), (3, 5), (16, 16)] {
            let grid = GridWarp::at_rest(columns, rows).expect("in range");
            grid.validate().expect("valid");
            for i in 0..=20 {
                for j in 0..=20 {
                    let uv = DVec2::new(f64::from(i) / 20.0, f64::from(j) / 20.0);
                    let warped = h.map(grid.map(uv));
                    let pinned = h.map(uv);
                    assert!(
                        ((warped - pinned) * 1920.0).length() < 1e-3,
                        "{columns}×{rows} at {uv}: {warped} against {pinned}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_moved_point_moves_the_picture_there_and_smoothly_around_it() {
        let mut grid = GridWarp::at_rest(5, 5).expect("in range");
        // The middle point pulled up and right.
        grid.points[12] = [0.55, 0.45];
        grid.validate().expect("still valid");
        let centre = grid.map(DVec2::splat(0.5));
        assert!(
            (centre - DVec2::new(0.55, 0.45)).length() < 1e-6,
            "{centre}"
        );
        // The corners stay, and a point half a cell away moves part of the way.
        assert!((grid.map(DVec2::ZERO) - DVec2::ZERO).length() < 1e-9);
        let near = grid.map(DVec2::new(0.625, 0.5)) - DVec2::new(0.625, 0.5);
        assert!(near.x > 0.0 && near.x < 0.05, "{near}");
    }

    #[test]
    fn grids_too_large_miscounted_or_folded_are_refused() {
        let huge = GridWarp {
            columns: 1000,
            rows: 1000,
            points: Vec::new(),
        };
        assert!(
            huge.validate()
                .expect_err("too large")
                .to_string()
                .contains("2 to 16")
        );
        assert!(GridWarp::at_rest(1, 4).is_err());
        let mut short = GridWarp::at_rest(4, 4).expect("in range");
        short.points.pop();
        assert!(
            short
                .validate()
                .expect_err("15 of 16")
                .to_string()
                .contains("16 points")
        );
        let mut folded = GridWarp::at_rest(3, 3).expect("in range");
        // The middle point pulled past its right neighbour: the cells left of it fold.
        folded.points[4] = [1.2, 0.5];
        let said = folded.validate().expect_err("folds").to_string();
        assert!(said.contains("folds"), "{said}");
        let mut nan = GridWarp::at_rest(2, 2).expect("in range");
        nan.points[3] = [f32::NAN, 1.0];
        assert!(
            nan.validate()
                .expect_err("NaN")
                .to_string()
                .contains("not a number")
        );
    }
}

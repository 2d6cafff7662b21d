//! The mesh an output's picture is drawn through onto its projector's raster: the picture's
//! unit square cut into cells, each vertex where the grid warp puts it, then through the corner
//! pin as a homogeneous clip position, so that the GPU's perspective-correct interpolation makes
//! the pin exact inside every triangle (a bilinear corner pin bends straight lines; this does
//! not).

use glam::{DVec2, DVec3};
use shared::projection::Projection;

/// One vertex: where it lands (clip space, homogeneous) and which point of the picture it is.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WarpVertex {
    /// `x, y, 0, w`: the raster point `(x / w, y / w)` in clip coordinates, y up.
    pub clip: [f32; 4],
    /// The picture's point, `(0, 0)` top-left to `(1, 1)` bottom-right.
    pub uv: [f32; 2],
}

/// Cells each way per grid cell: the grid's curves are followed by straight pieces this fine.
const CELLS_PER_GRID_CELL: u32 = 8;

/// The most cells each way (a 16-point grid: 15 × 8 = 120).
pub const MAX_CELLS: u32 = 120;

/// A warp's triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WarpMesh {
    /// Row by row, `(cells + 1)²` of them.
    pub vertices: Vec<WarpVertex>,
    /// Two triangles per cell.
    pub indices: Vec<u32>,
}

impl WarpMesh {
    /// The mesh of `projection`: one cell without a grid warp (the pin alone is exact), else
    /// [`CELLS_PER_GRID_CELL`] per grid cell each way.
    pub fn of(projection: &Projection) -> Self {
        let (columns, rows) = projection.grid.as_ref().map_or((1, 1), |grid| {
            let cells = |points: u16| {
                (u32::from(points).saturating_sub(1) * CELLS_PER_GRID_CELL).clamp(1, MAX_CELLS)
            };
            (cells(grid.columns), cells(grid.rows))
        });
        let raster_from_pinned = projection.pin.raster_from_picture().0;
        let mut vertices = Vec::with_capacity(((columns + 1) * (rows + 1)) as usize);
        for row in 0..=rows {
            for column in 0..=columns {
                let uv = DVec2::new(
                    f64::from(column) / f64::from(columns),
                    f64::from(row) / f64::from(rows),
                );
                let pinned = projection.grid.as_ref().map_or(uv, |grid| grid.map(uv));
                let DVec3 { x, y, z: w } = raster_from_pinned * pinned.extend(1.0);
                vertices.push(WarpVertex {
                    clip: clip_of(x, y, w),
                    uv: [uv.x as f32, uv.y as f32],
                });
            }
        }
        let mut indices = Vec::with_capacity((columns * rows * 6) as usize);
        let at = |column: u32, row: u32| row * (columns + 1) + column;
        for row in 0..rows {
            for column in 0..columns {
                let (a, b) = (at(column, row), at(column + 1, row));
                let (c, d) = (at(column + 1, row + 1), at(column, row + 1));
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
        Self { vertices, indices }
    }
}

/// The homogeneous raster point `(x, y, w)` (raster fractions, y down, `w > 0` inside a valid
/// pin) as a clip position: x from −1 to 1 across, y from 1 at the top to −1 at the bottom.
fn clip_of(x: f64, y: f64, w: f64) -> [f32; 4] {
    [(2.0 * x - w) as f32, (w - 2.0 * y) as f32, 0.0, w as f32]
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::projection::{CornerPin, GridWarp};

    /// Where a vertex lands on the raster, fractions, y down.
    fn raster(v: &WarpVertex) -> DVec2 {
        let [x, y, _, w] = v.clip.map(f64::from);
        DVec2::new((x / w + 1.0) / 2.0, (1.0 - y / w) / 2.0)
    }

    #[test]
    fn without_a_grid_the_four_corners_go_where_the_pin_says() {
        let projection = Projection {
            pin: CornerPin {
                corners: [[0.1, 0.05], [0.95, 0.0], [0.9, 0.9], [0.0, 1.0]],
            },
            ..Projection::default()
        };
        let mesh = WarpMesh::of(&projection);
        assert_eq!(mesh.vertices.len(), 4);
        assert_eq!(mesh.indices, [0, 1, 3, 0, 3, 2]);
        let order = [0, 1, 3, 2]; // row by row: tl, tr, bl, br
        for (corner, vertex) in projection.pin.corners.iter().zip(order) {
            let got = raster(&mesh.vertices[vertex]);
            let want = DVec2::new(f64::from(corner[0]), f64::from(corner[1]));
            assert!((got - want).length() < 1e-6, "{got} != {want}");
            assert!(mesh.vertices[vertex].clip[3] > 0.0, "w stays positive");
        }
    }

    #[test]
    fn with_a_grid_every_vertex_is_the_projections_own_point() {
        let mut grid = GridWarp::at_rest(4, 3).expect("a grid");
        grid.points[5] = [0.4, 0.55];
        let projection = Projection {
            grid: Some(grid),
            ..Projection::default()
        };
        let mesh = WarpMesh::of(&projection);
        let (columns, rows) = (3 * CELLS_PER_GRID_CELL, 2 * CELLS_PER_GRID_CELL);
        assert_eq!(mesh.vertices.len(), ((columns + 1) * (rows + 1)) as usize);
        assert_eq!(mesh.indices.len(), (columns * rows * 6) as usize);
        for vertex in &mesh.vertices {
            let uv = DVec2::new(f64::from(vertex.uv[0]), f64::from(vertex.uv[1]));
            let want = projection.raster_from_picture(uv);
            assert!((raster(vertex) - want).length() < 1e-6);
        }
        let largest = Projection {
            grid: Some(GridWarp::at_rest(16, 16).expect("a grid")),
            ..Projection::default()
        };
        assert_eq!(
            WarpMesh::of(&largest).vertices.len(),
            ((MAX_CELLS + 1) * (MAX_CELLS + 1)) as usize
        );
    }
}

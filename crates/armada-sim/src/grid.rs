//! A uniform grid over the map for finding what is near a point without looking at
//! everything: sensing, teammates' position reports and radio delivery each ask it.

use armada_runtime::Vec2;

/// Items (by index) bucketed by the cell their position falls in.
#[derive(Debug, Clone)]
pub struct Grid {
    /// One over the cell size (a multiply is cheaper than a divide).
    inv_cell: f64,
    origin: Vec2,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<u32>>,
}

impl Grid {
    /// A grid of `cell`-sized cells covering `width` by `height` from `origin`.
    pub fn new(origin: Vec2, width: f64, height: f64, cell: f64) -> Grid {
        let cols = ((width / cell).ceil() as usize).clamp(1, 4096);
        let rows = ((height / cell).ceil() as usize).clamp(1, 4096);
        Grid { inv_cell: 1.0 / cell, origin, cols, rows, cells: vec![Vec::new(); cols * rows] }
    }

    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        // Truncation, not `floor`: below the origin both give cells the clamp turns into 0,
        // and truncation is a single instruction where `floor` may be a library call.
        let cx = ((p.x - self.origin.x) * self.inv_cell) as i64;
        let cy = ((p.y - self.origin.y) * self.inv_cell) as i64;
        (cx.clamp(0, self.cols as i64 - 1) as usize, cy.clamp(0, self.rows as i64 - 1) as usize)
    }

    /// Empties every cell (keeping their memory).
    pub fn clear(&mut self) {
        for c in &mut self.cells {
            c.clear();
        }
    }

    /// Puts item `i` at `p`.
    pub fn insert(&mut self, i: usize, p: Vec2) {
        let (cx, cy) = self.cell_of(p);
        self.cells[cy * self.cols + cx].push(i as u32);
    }

    /// Calls `f` with every item in the cells that a circle of radius `r` around `p`
    /// touches (a superset of the items within `r`; the caller checks the distance).
    pub fn near(&self, p: Vec2, r: f64, mut f: impl FnMut(usize)) {
        let (x0, y0) = self.cell_of(p - Vec2::new(r, r));
        let (x1, y1) = self.cell_of(p + Vec2::new(r, r));
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for &i in &self.cells[cy * self.cols + cx] {
                    f(i as usize);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_finds_everything_within_the_radius() {
        let mut g = Grid::new(Vec2::ZERO, 1000.0, 1000.0, 100.0);
        let pts: Vec<Vec2> =
            (0..400).map(|i| Vec2::new((i * 37 % 1000) as f64, (i * 91 % 1000) as f64)).collect();
        for (i, p) in pts.iter().enumerate() {
            g.insert(i, *p);
        }
        let q = Vec2::new(420.0, 380.0);
        let mut found = Vec::new();
        g.near(q, 150.0, |i| found.push(i));
        for (i, p) in pts.iter().enumerate() {
            if p.dist(q) <= 150.0 {
                assert!(found.contains(&i), "{i} at {p:?} missed");
            }
        }
        assert!(found.len() < pts.len() / 2, "it looked at too much: {}", found.len());
    }
}

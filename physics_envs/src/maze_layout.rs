//! A maze grid: which cells are walls, which are free, and how qpos maps onto cells.

use crate::ProblemError;

/// An occupancy grid indexed `[row][col]`, read from a layout's `rows` strings.
#[derive(Debug, Clone, PartialEq)]
pub struct MazeLayout {
    walls: Vec<Vec<bool>>,
    /// Shift of the wall boxes in qpos coordinates (D4RL: walls sit at (r − 0.2, c − 0.2)).
    pub wall_offset: f32,
}

/// An axis-aligned block of wall cells `[row0, row1) × [col0, col1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WallBlock {
    /// First row.
    pub row0: usize,
    /// One past the last row.
    pub row1: usize,
    /// First column.
    pub col0: usize,
    /// One past the last column.
    pub col1: usize,
}

impl MazeLayout {
    /// Parses rows of `#` (wall), `O` and `G` (open). `file` names the source in errors.
    pub fn parse(rows: &[String], wall_offset: f32, file: &str) -> Result<Self, ProblemError> {
        let asset = |message: String| ProblemError::Asset {
            file: file.to_string(),
            message,
        };
        let width = rows.first().map(|r| r.chars().count()).unwrap_or(0);
        if width == 0 {
            return Err(asset("layout.rows is empty".into()));
        }
        let mut walls = Vec::with_capacity(rows.len());
        for (r, row) in rows.iter().enumerate() {
            if row.chars().count() != width {
                return Err(asset(format!(
                    "layout.rows[{r}] has {} cells, row 0 has {width}",
                    row.chars().count()
                )));
            }
            let cells = row
                .chars()
                .enumerate()
                .map(|(c, ch)| match ch {
                    '#' => Ok(true),
                    'O' | 'G' => Ok(false),
                    other => Err(asset(format!(
                        "layout.rows[{r}][{c}] = '{other}', expected '#', 'O' or 'G'"
                    ))),
                })
                .collect::<Result<Vec<_>, _>>()?;
            walls.push(cells);
        }
        let layout = Self { walls, wall_offset };
        let border_open = (0..layout.rows())
            .any(|r| !layout.is_wall(r, 0) || !layout.is_wall(r, width - 1))
            || (0..width).any(|c| !layout.is_wall(0, c) || !layout.is_wall(layout.rows() - 1, c));
        if border_open {
            return Err(asset("layout.rows: the border must be all walls".into()));
        }
        Ok(layout)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.walls.len()
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.walls[0].len()
    }

    /// Whether cell (r, c) is a wall; cells outside the grid count as walls.
    pub fn is_wall(&self, r: usize, c: usize) -> bool {
        self.walls
            .get(r)
            .and_then(|row| row.get(c))
            .copied()
            .unwrap_or(true)
    }

    /// The free cells in row-major order (D4RL sorts them the same way for resets).
    pub fn free_cells(&self) -> Vec<[usize; 2]> {
        (0..self.rows())
            .flat_map(|r| (0..self.cols()).map(move |c| [r, c]))
            .filter(|&[r, c]| !self.is_wall(r, c))
            .collect()
    }

    /// The cell whose (offset) square contains the qpos point, or `None` outside the grid.
    /// Cell (r, c) covers `[r − offset − 0.5, r − offset + 0.5)` along the row axis.
    pub fn cell_of(&self, qpos: [f32; 2]) -> Option<[usize; 2]> {
        let idx = |x: f32| {
            let i = (x + self.wall_offset + 0.5).floor();
            (i >= 0.0).then_some(i as usize)
        };
        let (r, c) = (idx(qpos[0])?, idx(qpos[1])?);
        (r < self.rows() && c < self.cols()).then_some([r, c])
    }

    /// The walls merged into maximal horizontal runs, then stacked vertically where runs line
    /// up. The union is exactly the set of wall cells; fewer boxes make collision detection
    /// cheaper and remove the internal edges between neighbouring cells.
    pub fn wall_blocks(&self) -> Vec<WallBlock> {
        let mut runs: Vec<WallBlock> = Vec::new();
        for r in 0..self.rows() {
            let mut c = 0;
            while c < self.cols() {
                if !self.is_wall(r, c) {
                    c += 1;
                    continue;
                }
                let start = c;
                while c < self.cols() && self.is_wall(r, c) {
                    c += 1;
                }
                let extends = runs
                    .iter_mut()
                    .find(|b| b.row1 == r && b.col0 == start && b.col1 == c);
                match extends {
                    Some(block) => block.row1 = r + 1,
                    None => runs.push(WallBlock {
                        row0: r,
                        row1: r + 1,
                        col0: start,
                        col1: c,
                    }),
                }
            }
        }
        runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(s: &[&str]) -> Vec<String> {
        s.iter().map(|r| r.to_string()).collect()
    }

    #[test]
    fn blocks_cover_exactly_the_walls() {
        let layout = MazeLayout::parse(
            &rows(&["#####", "#O#O#", "#O#O#", "#OOO#", "#####"]),
            0.2,
            "test",
        )
        .unwrap();
        let mut covered = vec![vec![0; 5]; 5];
        for b in layout.wall_blocks() {
            for row in covered.iter_mut().take(b.row1).skip(b.row0) {
                for cell in row.iter_mut().take(b.col1).skip(b.col0) {
                    *cell += 1;
                }
            }
        }
        for (r, row) in covered.iter().enumerate() {
            for (c, &n) in row.iter().enumerate() {
                assert_eq!(n, usize::from(layout.is_wall(r, c)), "cell ({r}, {c})");
            }
        }
        assert!(layout.wall_blocks().len() < 16);
    }

    #[test]
    fn bad_layouts_name_the_cell() {
        let err = MazeLayout::parse(&rows(&["###", "#x#", "###"]), 0.2, "f.toml").unwrap_err();
        assert!(err.to_string().contains("layout.rows[1][1] = 'x'"), "{err}");
        let err = MazeLayout::parse(&rows(&["###", "#O", "###"]), 0.2, "f.toml").unwrap_err();
        assert!(err.to_string().contains("rows[1] has 2 cells"), "{err}");
        let err = MazeLayout::parse(&rows(&["#O#", "#O#", "###"]), 0.2, "f.toml").unwrap_err();
        assert!(err.to_string().contains("border"), "{err}");
    }

    #[test]
    fn qpos_maps_to_offset_cells() {
        let layout = MazeLayout::parse(&rows(&["###", "#O#", "###"]), 0.2, "t").unwrap();
        assert_eq!(layout.cell_of([1.0, 1.0]), Some([1, 1]));
        assert_eq!(layout.cell_of([1.29, 0.31]), Some([1, 1]));
        assert_eq!(layout.cell_of([1.31, 1.0]), Some([2, 1]));
        assert_eq!(layout.cell_of([-1.0, 1.0]), None);
    }
}

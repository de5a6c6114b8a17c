//! Shortest paths on a maze grid by hard Q-iteration, as D4RL's waypoint planner computes them.
//!
//! D4RL `d4rl/pointmaze/q_iteration.py` and `gridcraft/grid_env.py`: five actions (noop,
//! up = (0, −1), down = (0, +1), left = (−1, 0), right = (+1, 0)) in (row, col); walls block
//! moves; reward 1 in the target cell; 50 iterations at discount 0.99; the greedy policy
//! breaks ties towards the lower action index.

use physics_envs::MazeLayout;

/// Cell offsets of the five grid actions, in D4RL's order.
pub const MOVES: [[isize; 2]; 5] = [[0, 0], [0, -1], [0, 1], [-1, 0], [1, 0]];

/// Iterations of Q-iteration (D4RL `_new_target`: `num_itrs=50`).
pub const ITERATIONS: usize = 50;
/// Discount (D4RL: `discount=0.99`).
pub const DISCOUNT: f64 = 0.99;
/// Longest greedy rollout (D4RL: `max_ts = 100`).
pub const MAX_ROLLOUT: usize = 100;

/// The cell reached from `cell` by move `a`: blocked moves stay put.
pub fn step_cell(layout: &MazeLayout, cell: [usize; 2], a: usize) -> [usize; 2] {
    let [dr, dc] = MOVES[a];
    let r = cell[0] as isize + dr;
    let c = cell[1] as isize + dc;
    if r < 0 || c < 0 || layout.is_wall(r as usize, c as usize) {
        cell
    } else {
        [r as usize, c as usize]
    }
}

/// Q-values `q[cell][action]`, cells indexed `r·cols + c`.
pub fn q_values(layout: &MazeLayout, target: [usize; 2]) -> Vec<[f64; 5]> {
    let cols = layout.cols();
    let n = layout.rows() * cols;
    let idx = |cell: [usize; 2]| cell[0] * cols + cell[1];
    let next: Vec<[usize; 5]> = (0..n)
        .map(|s| std::array::from_fn(|a| idx(step_cell(layout, [s / cols, s % cols], a))))
        .collect();
    let mut q = vec![[0.0f64; 5]; n];
    for _ in 0..ITERATIONS {
        let v: Vec<f64> = q
            .iter()
            .map(|row| row.iter().copied().fold(f64::MIN, f64::max))
            .collect();
        for s in 0..n {
            let reward = f64::from(u8::from(s == idx(target)));
            for a in 0..5 {
                q[s][a] = reward + DISCOUNT * v[next[s][a]];
            }
        }
    }
    q
}

/// The first action with the largest value.
fn argmax(row: &[f64; 5]) -> usize {
    (1..5).fold(0, |best, a| if row[a] > row[best] { a } else { best })
}

/// The cells the greedy policy visits from `start` (exclusive) to `target` (inclusive).
pub fn greedy_path(layout: &MazeLayout, start: [usize; 2], target: [usize; 2]) -> Vec<[usize; 2]> {
    let q = q_values(layout, target);
    let cols = layout.cols();
    let mut cell = start;
    let mut path = Vec::new();
    for _ in 0..MAX_ROLLOUT {
        cell = step_cell(layout, cell, argmax(&q[cell[0] * cols + cell[1]]));
        path.push(cell);
        if cell == target {
            break;
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;
    use physics_envs::tasks::maze_goal::Maze2d;

    /// Breadth-first distances from `from`, the independent check of shortest paths.
    fn bfs(layout: &MazeLayout, from: [usize; 2]) -> std::collections::HashMap<[usize; 2], usize> {
        let mut dist = std::collections::HashMap::from([(from, 0)]);
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(cell) = queue.pop_front() {
            for a in 1..5 {
                let next = step_cell(layout, cell, a);
                if !dist.contains_key(&next) {
                    dist.insert(next, dist[&cell] + 1);
                    queue.push_back(next);
                }
            }
        }
        dist
    }

    #[test]
    fn paths_are_shortest_and_end_at_the_target() {
        let maze = Maze2d::load().unwrap();
        let layout = maze.layout();
        let cells = layout.free_cells();
        for &start in &cells {
            let dist = bfs(layout, start);
            for &target in &cells {
                let path = greedy_path(layout, start, target);
                assert_eq!(path.last(), Some(&target), "{start:?} -> {target:?}");
                assert_eq!(
                    path.len(),
                    dist[&target].max(1),
                    "{start:?} -> {target:?} is not shortest"
                );
                let mut prev = start;
                for &c in &path {
                    assert!(!layout.is_wall(c[0], c[1]));
                    assert!(
                        prev.iter()
                            .zip(c)
                            .map(|(a, b)| a.abs_diff(b))
                            .sum::<usize>()
                            <= 1
                    );
                    prev = c;
                }
            }
        }
        assert_eq!(greedy_path(layout, [2, 2], [2, 2]), vec![[2, 2]]);
    }
}

//! The request obstacles of `sonnplan bench --obstacles on-path|random N`:
//! one 6 cm box at the tool's position in the middle of the pair's
//! unobstructed path, or `N` boxes with edges of 4–8 cm (turned about z)
//! around the scene's barrier, each redrawn until it does not touch the arm
//! at the pair's start or goal (a request whose end lies in a box measures
//! the validation, not the search).

use rand::SeedableRng;
use sonnplan_ipc::{Obstacle, PlanRequest};

use super::Pair;
use crate::plan::check::SceneCheck;
use crate::plan::MotionCheck;
use crate::robot::Robot;
use crate::scene::obstacle_spec::random_box;

/// Half extent of the box on the path (metres): a 6 cm cube.
pub const ON_PATH_HALF: f32 = 0.03;
/// Half extents of the random boxes (metres): edges of 4–8 cm.
pub const RANDOM_HALF: [f32; 2] = [0.02, 0.04];
/// Draws per random box before it is kept although it touches an end.
pub const MAX_DRAWS: usize = 200;

/// The box on the path: a cube of [`ON_PATH_HALF`] at the tool's position at
/// the middle waypoint of `path` (the pair's plan without obstacles).
pub fn on_path_box(robot: &Robot, path: &[Vec<f64>]) -> Obstacle {
    let mid = &path[path.len() / 2];
    let c = robot.tool_pose(mid).translation.vector;
    Obstacle::new_box(
        [c.x as f32, c.y as f32, c.z as f32],
        [ON_PATH_HALF; 3],
        [0.0; 4],
    )
}

/// `n` random boxes in `[lo, hi]` (centres), seeded, none touching the arm
/// (`check`'s robot) at `pair`'s start or goal.
pub fn free_boxes(
    check: &mut SceneCheck,
    pair: &Pair,
    n: usize,
    seed: u64,
    lo: [f64; 3],
    hi: [f64; 3],
) -> Vec<Obstacle> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let dof = pair.dof;
    let ends: [Vec<f64>; 2] =
        [pair.start, pair.goal].map(|q| q[..dof].iter().map(|&v| v as f64).collect());
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut b = random_box(&mut rng, lo, hi, RANDOM_HALF);
        for _ in 1..MAX_DRAWS {
            if !touches_an_end(check, pair, &b, &ends) {
                break;
            }
            b = random_box(&mut rng, lo, hi, RANDOM_HALF);
        }
        out.push(b);
    }
    out
}

/// Whether box `b` touches the arm at either end (the static scene does not count).
fn touches_an_end(check: &mut SceneCheck, pair: &Pair, b: &Obstacle, ends: &[Vec<f64>; 2]) -> bool {
    let req = PlanRequest::new(0, &pair.start[..pair.dof], &pair.goal[..pair.dof], 1)
        .with_obstacles(std::slice::from_ref(b));
    if check.begin(&req).is_err() {
        return true;
    }
    ends.iter()
        .any(|q| matches!(check.config_free(q), Err(k) if k > 0))
}

//! A dense re-check of a joint-space path for any robot (tools such as
//! `plot network`, and the sweep's own tests): the arm's capsules
//! ([`Robot::capsules`]) at finely spaced states along every segment, parry
//! distances to the request's obstacles (shapes built here from the wire
//! fields, not by [`super::obstacles`]) and to the static scene. It shares the
//! product's FK, capsules and motion bound (the sample spacing), so it cannot
//! catch a fault in those: served UR3 paths are verified by
//! [`super::independent`], which shares nothing. This one stays for robots
//! other than the UR3, whose DH table the independent one hard-codes.

use parry3d::math::{Pose, Rotation, Vector};
use parry3d::shape::{Ball, Cuboid, Shape};
use sonnplan_ipc::{Obstacle, OBSTACLE_SPHERE};

use super::{capsule_distance, to_parry, Scene};
use crate::robot::Robot;

/// The closest approach found along a path.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// Smallest capsule–obstacle distance seen (m; 0 = touching).
    pub distance: f64,
    /// Segment index of that state (waypoint `k` → `k + 1`).
    pub segment: usize,
    /// Fraction along the segment.
    pub fraction: f64,
    /// Link of the capsule.
    pub link: String,
    /// `obstacle k` for request obstacle `k`, else the scene obstacle's name.
    pub obstacle: String,
    /// States sampled.
    pub samples: usize,
    /// Bound on how much closer than `distance` the arm can come between
    /// samples (m): half the largest motion between two samples.
    pub slack_m: f64,
}

fn wire_shape(o: &Obstacle) -> (Pose, Box<dyn Shape>) {
    let t = Vector::new(o.center[0], o.center[1], o.center[2]);
    if o.kind == OBSTACLE_SPHERE {
        return (
            Pose::from_translation(t),
            Box::new(Ball::new(o.half_extents[0])),
        );
    }
    let r = o.rotation;
    let rot = if r == [0.0; 4] {
        Rotation::IDENTITY
    } else {
        Rotation::from_xyzw(r[0], r[1], r[2], r[3]).normalize()
    };
    let h = o.half_extents;
    (
        Pose::from_parts(t, rot),
        Box::new(Cuboid::new(Vector::new(h[0], h[1], h[2]))),
    )
}

/// Samples every segment of `path` so that no capsule point moves more than
/// `step_m` between samples (by [`Robot::max_point_displacement`]), and returns
/// the smallest distance from any capsule to any of `obstacles` and (when given)
/// to the scene's obstacles (scene exemptions honoured). Allocates; not for the
/// hot path.
pub fn path_clearance(
    robot: &Robot,
    obstacles: &[Obstacle],
    scene: Option<&Scene>,
    path: &[Vec<f64>],
    step_m: f64,
) -> Clearance {
    let shapes: Vec<(Pose, Box<dyn Shape>, String)> = obstacles
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let (p, s) = wire_shape(o);
            (p, s, format!("obstacle {k}"))
        })
        .chain(scene.into_iter().flat_map(|s| {
            s.obstacles().iter().map(|o| {
                let c = to_parry(o.center);
                let b: Box<dyn Shape> = Box::new(Cuboid::new(to_parry(o.half_extents)));
                (Pose::from_translation(c), b, o.name.clone())
            })
        }))
        .collect();
    let exempt = |link: &str, name: &str| {
        scene.is_some_and(|s| s.exempt_pairs().iter().any(|(l, o)| l == link && o == name))
    };
    let mut best = Clearance {
        distance: f64::INFINITY,
        segment: 0,
        fraction: 0.0,
        link: String::new(),
        obstacle: String::new(),
        samples: 0,
        slack_m: 0.0,
    };
    let step = if step_m > 0.0 { step_m } else { 1e-3 };
    for (k, w) in path.windows(2).enumerate() {
        let n = ((robot.max_point_displacement(&w[0], &w[1]) / step).ceil() as usize).max(1);
        best.slack_m = best.slack_m.max(0.5 * step);
        for i in 0..=n {
            best.samples += 1;
            let s = i as f64 / n as f64;
            let q: Vec<f64> = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| a + s * (b - a))
                .collect();
            for c in robot.capsules(&q) {
                for (pose, shape, name) in &shapes {
                    if exempt(&c.link, name) {
                        continue;
                    }
                    let d = capsule_distance(c.a, c.b, c.radius, pose, shape.as_ref());
                    if d < best.distance {
                        best.distance = d;
                        best.segment = k;
                        best.fraction = s;
                        best.link = c.link.clone();
                        best.obstacle = name.clone();
                    }
                }
            }
        }
    }
    best
}

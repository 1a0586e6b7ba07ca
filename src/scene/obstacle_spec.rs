//! Request obstacles from text and at random: the one parser of the
//! `--obstacle` argument (`sonnplan plan`, tools) and the seeded random boxes
//! of `sonnplan bench --obstacles N`.
//!
//! Syntax (metres, robot base frame): `box:cx,cy,cz,hx,hy,hz[,qx,qy,qz,qw]`
//! (centre, half extents, optional rotation quaternion) or `sphere:cx,cy,cz,r`.

use rand::{Rng, SeedableRng};
use sonnplan_ipc::Obstacle;
use thiserror::Error;

/// Why an obstacle argument could not be parsed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObstacleSpecError {
    /// No `box:` / `sphere:` prefix.
    #[error("obstacle {0:?}: start with `box:` or `sphere:` (box:cx,cy,cz,hx,hy,hz[,qx,qy,qz,qw] or sphere:cx,cy,cz,r, metres)")]
    Kind(String),
    /// A value is not a number.
    #[error("obstacle {spec:?}: {value:?} is not a number")]
    Number {
        /// The argument.
        spec: String,
        /// The bad value.
        value: String,
    },
    /// Wrong number of values for the kind.
    #[error("obstacle {spec:?}: {got} values; a box takes 6 (centre, half extents) or 10 (+ quaternion x,y,z,w), a sphere 4 (centre, radius)")]
    Count {
        /// The argument.
        spec: String,
        /// Values given.
        got: usize,
    },
}

/// Parses one `box:…` or `sphere:…` argument. Values are not range-checked here:
/// the service validates them (and the CLI runs the same validation before sending).
pub fn parse_obstacle(spec: &str) -> Result<Obstacle, ObstacleSpecError> {
    let (kind, rest) = spec
        .split_once(':')
        .ok_or_else(|| ObstacleSpecError::Kind(spec.into()))?;
    let v: Vec<f32> = rest
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f32>()
                .map_err(|_| ObstacleSpecError::Number {
                    spec: spec.into(),
                    value: x.trim().into(),
                })
        })
        .collect::<Result<_, _>>()?;
    let count = || ObstacleSpecError::Count {
        spec: spec.into(),
        got: v.len(),
    };
    match kind.trim() {
        "box" => {
            if v.len() != 6 && v.len() != 10 {
                return Err(count());
            }
            let rot = if v.len() == 10 {
                [v[6], v[7], v[8], v[9]]
            } else {
                [0.0; 4]
            };
            Ok(Obstacle::new_box(
                [v[0], v[1], v[2]],
                [v[3], v[4], v[5]],
                rot,
            ))
        }
        "sphere" => {
            if v.len() != 4 {
                return Err(count());
            }
            Ok(Obstacle::new_sphere([v[0], v[1], v[2]], v[3]))
        }
        _ => Err(ObstacleSpecError::Kind(spec.into())),
    }
}

/// The text form [`parse_obstacle`] reads (for messages, plots and JSON).
pub fn format_obstacle(o: &Obstacle) -> String {
    let j = |v: &[f32]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    if o.kind == sonnplan_ipc::OBSTACLE_SPHERE {
        format!("sphere:{},{}", j(&o.center), o.half_extents[0])
    } else if o.rotation == [0.0; 4] {
        format!("box:{},{}", j(&o.center), j(&o.half_extents))
    } else {
        format!(
            "box:{},{},{}",
            j(&o.center),
            j(&o.half_extents),
            j(&o.rotation)
        )
    }
}

/// `n` seeded random boxes with centres in `[lo, hi]` (m), half extents 1–4 cm,
/// turned about z by a random angle.
pub fn random_boxes(n: usize, seed: u64, lo: [f64; 3], hi: [f64; 3]) -> Vec<Obstacle> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| random_box(&mut rng, lo, hi, [0.01, 0.04]))
        .collect()
}

/// One box as [`random_boxes`] draws them, with half extents in `half` (metres).
pub fn random_box(rng: &mut impl Rng, lo: [f64; 3], hi: [f64; 3], half: [f32; 2]) -> Obstacle {
    let c: [f32; 3] = std::array::from_fn(|k| rng.random_range(lo[k]..=hi[k]) as f32);
    let h: [f32; 3] = std::array::from_fn(|_| rng.random_range(half[0]..=half[1]));
    let yaw = rng.random_range(0.0f32..std::f32::consts::PI);
    Obstacle::new_box(c, h, [0.0, 0.0, (0.5 * yaw).sin(), (0.5 * yaw).cos()])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_boxes_and_spheres_and_names_mistakes() {
        let b = parse_obstacle("box:0.3,0.1,0.2,0.05,0.05,0.1").unwrap();
        assert_eq!(
            b,
            Obstacle::new_box([0.3, 0.1, 0.2], [0.05, 0.05, 0.1], [0.0; 4])
        );
        let r = parse_obstacle("box: 0.3, 0.1, 0.2, 0.05, 0.05, 0.1, 0, 0, 0.6, 0.8").unwrap();
        assert_eq!(r.rotation, [0.0, 0.0, 0.6, 0.8]);
        let s = parse_obstacle("sphere:0,0.3,0.4,0.05").unwrap();
        assert_eq!(s, Obstacle::new_sphere([0.0, 0.3, 0.4], 0.05));
        for o in [b, r, s] {
            assert_eq!(parse_obstacle(&format_obstacle(&o)).unwrap(), o);
        }
        assert!(matches!(
            parse_obstacle("cube:1,2,3"),
            Err(ObstacleSpecError::Kind(_))
        ));
        assert!(matches!(
            parse_obstacle("0.3,0.1"),
            Err(ObstacleSpecError::Kind(_))
        ));
        assert!(matches!(
            parse_obstacle("sphere:0,0,x,1"),
            Err(ObstacleSpecError::Number { value, .. }) if value == "x"
        ));
        assert!(matches!(
            parse_obstacle("box:1,2,3,4,5,6,7"),
            Err(ObstacleSpecError::Count { got: 7, .. })
        ));
        assert!(matches!(
            parse_obstacle("sphere:1,2,3"),
            Err(ObstacleSpecError::Count { got: 3, .. })
        ));
    }

    #[test]
    fn random_boxes_are_seeded_and_inside_the_region() {
        let (lo, hi) = ([0.1, -0.2, 0.0], [0.5, 0.2, 0.3]);
        let a = random_boxes(8, 3, lo, hi);
        assert_eq!(a, random_boxes(8, 3, lo, hi));
        assert_ne!(a, random_boxes(8, 4, lo, hi));
        let w = {
            let mut w = [Obstacle::default(); sonnplan_ipc::MAX_OBSTACLES];
            w.copy_from_slice(&a);
            w
        };
        assert!(crate::scene::obstacles::RequestObstacles::from_wire(&w, 8).is_ok());
        for o in &a {
            assert!((0..3)
                .all(|k| o.center[k] as f64 >= lo[k] - 1e-6 && o.center[k] as f64 <= hi[k] + 1e-6));
        }
    }
}

//! Request-time obstacles: the boxes and spheres of a [`PlanRequest`]
//! (`sonnplan_ipc::Obstacle`, robot base frame, metres) validated into parry
//! shapes, in fixed arrays (no allocation per request).
//!
//! Validation, in this order, reports the first fault with the obstacle's index:
//! `n_obstacles > MAX_OBSTACLES` → `TOO_MANY_OBSTACLES`; then for each used slot
//! `k`: an unknown `kind` → `OBSTACLE_UNKNOWN_KIND`; non-zero `_pad`, or a
//! sphere's `half_extents[1..]`/`rotation` → `OBSTACLE_UNUSED_NOT_ZERO`; a NaN or
//! infinite field, or a box rotation that cannot be normalised (norm below
//! [`MIN_ROTATION_NORM`], but not all zero) → `OBSTACLE_NON_FINITE`; a size
//! (half extent, radius) that is not positive or above [`MAX_OBSTACLE_SIZE_M`]
//! → `OBSTACLE_BAD_SIZE`; finally slots from `n_obstacles` on must be all zero →
//! `OBSTACLE_UNUSED_NOT_ZERO` (index of the slot). A box rotation is normalised;
//! all zero means identity.
//!
//! [`PlanRequest`]: sonnplan_ipc::PlanRequest

use parry3d::math::{Pose, Rotation, Vector};
use parry3d::query;
use parry3d::shape::{Ball, Capsule, Cuboid};
use sonnplan_ipc::{Detail, Obstacle, MAX_OBSTACLES, OBSTACLE_BOX, OBSTACLE_SPHERE};
use thiserror::Error;

use super::ObstacleSet;

/// Largest half extent or radius accepted (m): far beyond any robot cell, small
/// enough that every bound stays finite in f32.
pub const MAX_OBSTACLE_SIZE_M: f32 = 1000.0;
/// Smallest norm of a non-zero rotation quaternion that is normalised.
pub const MIN_ROTATION_NORM: f64 = 1e-6;

/// Why a request's obstacles were refused. Every variant maps to one wire
/// [`Detail`] and an index ([`ObstacleError::detail`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum ObstacleError {
    /// `n_obstacles` is above `MAX_OBSTACLES`.
    #[error("{0} obstacles given, at most {MAX_OBSTACLES} are allowed; merge or drop some")]
    TooMany(u32),
    /// A used slot has a `kind` other than box or sphere.
    #[error("obstacle {0} has an unknown kind; use OBSTACLE_BOX (1) or OBSTACLE_SPHERE (2)")]
    UnknownKind(u32),
    /// Padding, a field the kind does not use, or an unused slot is not zero.
    #[error("obstacle {0} has non-zero padding or unused fields (a sphere uses only center and half_extents[0]; slots from n_obstacles on must be zeroed)")]
    UnusedNotZero(u32),
    /// A NaN or infinite field, or a rotation that cannot be normalised.
    #[error("obstacle {0} has a NaN or infinite value, or a near-zero rotation quaternion (all zero means no rotation)")]
    NonFinite(u32),
    /// A size that is not positive or too large.
    #[error(
        "obstacle {0} has a half extent or radius that is not in (0, {MAX_OBSTACLE_SIZE_M}] m"
    )]
    BadSize(u32),
}

impl ObstacleError {
    /// The wire `detail` and `detail_index` of this refusal.
    pub fn detail(self) -> (Detail, u32) {
        match self {
            ObstacleError::TooMany(n) => (Detail::TooManyObstacles, n),
            ObstacleError::UnknownKind(i) => (Detail::ObstacleUnknownKind, i),
            ObstacleError::UnusedNotZero(i) => (Detail::ObstacleUnusedNotZero, i),
            ObstacleError::NonFinite(i) => (Detail::ObstacleNonFinite, i),
            ObstacleError::BadSize(i) => (Detail::ObstacleBadSize, i),
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Shape {
    Cuboid(Cuboid),
    Ball(Ball),
}

/// One validated obstacle: its parry shape and pose, and its world bounds.
#[derive(Debug, Clone, Copy)]
pub struct ShapeObstacle {
    pose: Pose,
    shape: Shape,
    lo: [f64; 3],
    hi: [f64; 3],
}

impl ShapeObstacle {
    const EMPTY: ShapeObstacle = ShapeObstacle {
        pose: Pose::IDENTITY,
        shape: Shape::Ball(Ball { radius: 0.0 }),
        lo: [0.0; 3],
        hi: [0.0; 3],
    };

    /// Axis-aligned bounds `(min, max)` (m), slightly padded.
    pub fn aabb(&self) -> ([f64; 3], [f64; 3]) {
        (self.lo, self.hi)
    }

    /// The obstacle's shape as plain numbers: centre, half extents (a
    /// sphere's are zero), the rotation's matrix (world from obstacle, rows)
    /// and the radius the shape is rounded by (a sphere's radius, 0 for a box).
    pub fn primitive(&self) -> ([f64; 3], [f64; 3], [[f64; 3]; 3], f64) {
        let t = self.pose.translation;
        let c = [t.x as f64, t.y as f64, t.z as f64];
        let r = self.pose.rotation;
        let m = rotation_matrix([r.x as f64, r.y as f64, r.z as f64, r.w as f64]);
        match &self.shape {
            Shape::Cuboid(b) => {
                let h = b.half_extents;
                (c, [h.x as f64, h.y as f64, h.z as f64], m, 0.0)
            }
            Shape::Ball(b) => (c, [0.0; 3], m, b.radius as f64),
        }
    }

    /// Distance (m) from a capsule to this obstacle (0 when touching), measured
    /// as [`super::capsule_distance`] measures it.
    pub fn distance_to(&self, capsule: &Capsule) -> f64 {
        let p = |v: Vector| [v.x as f64, v.y as f64, v.z as f64];
        let shape: &dyn parry3d::shape::Shape = match &self.shape {
            Shape::Cuboid(c) => c,
            Shape::Ball(b) => b,
        };
        let (a, b, r) = (p(capsule.segment.a), p(capsule.segment.b), capsule.radius);
        super::capsule_distance(a, b, r as f64, &self.pose, shape)
    }
}

/// A request's obstacles as parry shapes, at most [`MAX_OBSTACLES`], in wire order.
#[derive(Debug, Clone, Copy)]
pub struct RequestObstacles {
    n: usize,
    items: [ShapeObstacle; MAX_OBSTACLES],
}

impl Default for RequestObstacles {
    fn default() -> Self {
        Self::EMPTY
    }
}

fn finite(v: &[f32]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl RequestObstacles {
    /// No obstacles.
    pub const EMPTY: RequestObstacles = RequestObstacles {
        n: 0,
        items: [ShapeObstacle::EMPTY; MAX_OBSTACLES],
    };

    /// Validates `wire[..n_obstacles]` (and that the rest of `wire` is zero) into shapes.
    /// Never panics, whatever the fields hold; allocates nothing.
    pub fn from_wire(wire: &[Obstacle], n_obstacles: u32) -> Result<Self, ObstacleError> {
        let mut out = Self::EMPTY;
        out.set_from_wire(wire, n_obstacles)?;
        Ok(out)
    }

    /// [`RequestObstacles::from_wire`] in place (empty on error).
    pub fn set_from_wire(
        &mut self,
        wire: &[Obstacle],
        n_obstacles: u32,
    ) -> Result<(), ObstacleError> {
        self.n = 0;
        let n = n_obstacles as usize;
        if n > MAX_OBSTACLES || n > wire.len() {
            return Err(ObstacleError::TooMany(n_obstacles));
        }
        for (k, o) in wire[..n].iter().enumerate() {
            self.items[k] = validate_one(o, k as u32)?;
        }
        if let Some(k) = wire[n..].iter().position(|o| *o != Obstacle::default()) {
            return Err(ObstacleError::UnusedNotZero((n + k) as u32));
        }
        self.n = n;
        Ok(())
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True without obstacles.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Obstacle `i` (`i < len()`).
    pub fn get(&self, i: usize) -> &ShapeObstacle {
        &self.items[..self.n][i]
    }
}

fn validate_one(o: &Obstacle, k: u32) -> Result<ShapeObstacle, ObstacleError> {
    if o.kind != OBSTACLE_BOX && o.kind != OBSTACLE_SPHERE {
        return Err(ObstacleError::UnknownKind(k));
    }
    if o._pad != 0 {
        return Err(ObstacleError::UnusedNotZero(k));
    }
    let sphere = o.kind == OBSTACLE_SPHERE;
    // Sphere: only centre and radius; compare bit patterns so -0.0 and NaN count as set.
    if sphere
        && (o.half_extents[1..].iter().any(|v| v.to_bits() != 0)
            || o.rotation.iter().any(|v| v.to_bits() != 0))
    {
        return Err(ObstacleError::UnusedNotZero(k));
    }
    if !(finite(&o.center) && finite(&o.half_extents) && finite(&o.rotation)) {
        return Err(ObstacleError::NonFinite(k));
    }
    let sizes = if sphere {
        &o.half_extents[..1]
    } else {
        &o.half_extents[..]
    };
    if !sizes.iter().all(|&h| h > 0.0 && h <= MAX_OBSTACLE_SIZE_M) {
        return Err(ObstacleError::BadSize(k));
    }
    let c = o.center.map(|v| v as f64);
    let t = Vector::new(o.center[0], o.center[1], o.center[2]);
    // Bounds padding: covers the f32 rounding of pose and shape.
    let slack = |h: f64| 1e-5 + 1e-6 * (h + c.iter().map(|v| v.abs()).fold(0.0, f64::max));
    if sphere {
        let r = o.half_extents[0] as f64;
        let p = slack(r);
        return Ok(ShapeObstacle {
            pose: Pose::from_translation(t),
            shape: Shape::Ball(Ball::new(o.half_extents[0])),
            lo: c.map(|v| v - r - p),
            hi: c.map(|v| v + r + p),
        });
    }
    let q = o.rotation.map(|v| v as f64);
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let q = if q.iter().all(|v| *v == 0.0) {
        [0.0, 0.0, 0.0, 1.0]
    } else if norm >= MIN_ROTATION_NORM && norm.is_finite() {
        q.map(|v| v / norm)
    } else {
        return Err(ObstacleError::NonFinite(k));
    };
    let rot = Rotation::from_xyzw(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32).normalize();
    // World half extents of the rotated box: |R| · h, R from the (f64) unit quaternion.
    let m = rotation_matrix(q);
    let h = o.half_extents.map(|v| v as f64);
    let ext: [f64; 3] = std::array::from_fn(|r| (0..3).map(|col| m[r][col].abs() * h[col]).sum());
    let p = slack(h.iter().fold(0.0, |a: f64, b| a.max(*b)));
    Ok(ShapeObstacle {
        pose: Pose::from_parts(t, rot),
        shape: Shape::Cuboid(Cuboid::new(Vector::new(
            o.half_extents[0],
            o.half_extents[1],
            o.half_extents[2],
        ))),
        lo: std::array::from_fn(|i| c[i] - ext[i] - p),
        hi: std::array::from_fn(|i| c[i] + ext[i] + p),
    })
}

/// Rotation matrix of a unit quaternion `(x, y, z, w)`.
fn rotation_matrix([x, y, z, w]: [f64; 4]) -> [[f64; 3]; 3] {
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

impl ObstacleSet for RequestObstacles {
    fn n_obstacles(&self) -> usize {
        self.n
    }

    fn obstacle_aabb(&self, i: usize) -> ([f64; 3], [f64; 3]) {
        self.items[i].aabb()
    }

    fn capsule_touches(&self, i: usize, capsule: &Capsule) -> bool {
        let o = &self.items[i];
        let r = match &o.shape {
            Shape::Cuboid(c) => query::intersection_test(&Pose::IDENTITY, capsule, &o.pose, c),
            Shape::Ball(b) => query::intersection_test(&Pose::IDENTITY, capsule, &o.pose, b),
        };
        r.map(|r| r.intersecting).unwrap_or(true) // unsupported pair: be conservative
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn wire(list: &[Obstacle]) -> [Obstacle; MAX_OBSTACLES] {
        let mut w = [Obstacle::default(); MAX_OBSTACLES];
        w[..list.len()].copy_from_slice(list);
        w
    }

    #[test]
    fn boxes_and_spheres_validate_and_bound_their_shapes() {
        let rot = [
            0.0,
            0.0,
            (0.25f32 * std::f32::consts::PI).sin(),
            (0.25f32 * std::f32::consts::PI).cos(),
        ];
        let w = wire(&[
            Obstacle::new_box([0.3, 0.1, 0.2], [0.1, 0.02, 0.05], [0.0; 4]),
            Obstacle::new_sphere([0.0, 0.3, 0.4], 0.05),
            // 90° about z, given unnormalised (×3).
            Obstacle::new_box([0.0, 0.0, 0.0], [0.1, 0.02, 0.05], rot.map(|v| 3.0 * v)),
        ]);
        let o = RequestObstacles::from_wire(&w, 3).unwrap();
        assert_eq!(o.len(), 3);
        let (lo, hi) = o.get(0).aabb();
        assert!((lo[0] - 0.2).abs() < 1e-4 && (hi[1] - 0.12).abs() < 1e-4);
        // The rotated box: x and y extents swap.
        let (lo, hi) = o.get(2).aabb();
        assert!(
            (hi[0] - 0.02).abs() < 1e-4 && (hi[1] - 0.1).abs() < 1e-4,
            "{lo:?} {hi:?}"
        );
        let probe =
            |a: [f32; 3], b: [f32; 3], r: f32| Capsule::new(Vector::from(a), Vector::from(b), r);
        assert!(o.capsule_touches(2, &probe([0.0, 0.09, 0.0], [0.0, 0.09, 0.01], 0.001)));
        assert!(!o.capsule_touches(2, &probe([0.09, 0.0, 0.0], [0.09, 0.0, 0.01], 0.001)));
        assert!(o.capsule_touches(1, &probe([0.0, 0.3, 0.5], [0.0, 0.3, 0.6], 0.06)));
        assert!(!o.capsule_touches(1, &probe([0.0, 0.3, 0.5], [0.0, 0.3, 0.6], 0.04)));
        assert!(
            (o.get(1)
                .distance_to(&probe([0.0, 0.3, 0.5], [0.0, 0.3, 0.6], 0.04))
                - 0.01)
                .abs()
                < 1e-5
        );
    }

    #[test]
    fn each_fault_has_its_detail_and_index() {
        let good = Obstacle::new_box([0.3, 0.1, 0.2], [0.1, 0.02, 0.05], [0.0; 4]);
        let ball = Obstacle::new_sphere([0.0, 0.3, 0.4], 0.05);
        let check = |bad: Obstacle, d: Detail| {
            let w = wire(&[good, ball, bad]);
            let e = RequestObstacles::from_wire(&w, 3).unwrap_err();
            assert_eq!(e.detail(), (d, 2), "{bad:?}");
        };
        check(Obstacle { kind: 0, ..good }, Detail::ObstacleUnknownKind);
        check(Obstacle { kind: 3, ..good }, Detail::ObstacleUnknownKind);
        check(Obstacle { _pad: 1, ..good }, Detail::ObstacleUnusedNotZero);
        check(
            Obstacle {
                half_extents: [0.1, 0.1, 0.0],
                ..ball
            },
            Detail::ObstacleUnusedNotZero,
        );
        check(
            Obstacle {
                rotation: [0.0, 0.0, 0.0, 1.0],
                ..ball
            },
            Detail::ObstacleUnusedNotZero,
        );
        check(
            Obstacle {
                center: [f32::NAN, 0.0, 0.0],
                ..good
            },
            Detail::ObstacleNonFinite,
        );
        check(
            Obstacle {
                rotation: [0.0, f32::INFINITY, 0.0, 1.0],
                ..good
            },
            Detail::ObstacleNonFinite,
        );
        check(
            Obstacle {
                rotation: [1e-30, 0.0, 0.0, 0.0],
                ..good
            },
            Detail::ObstacleNonFinite,
        );
        check(
            Obstacle {
                half_extents: [0.1, -0.1, 0.1],
                ..good
            },
            Detail::ObstacleBadSize,
        );
        check(
            Obstacle {
                half_extents: [0.0, 0.1, 0.1],
                ..good
            },
            Detail::ObstacleBadSize,
        );
        check(
            Obstacle {
                half_extents: [0.1, 0.1, 1e9],
                ..good
            },
            Detail::ObstacleBadSize,
        );
        check(
            Obstacle {
                half_extents: [-1.0, 0.0, 0.0],
                ..ball
            },
            Detail::ObstacleBadSize,
        );
        let w = wire(&[good, ball]);
        assert_eq!(
            RequestObstacles::from_wire(&w, 1).unwrap_err().detail(),
            (Detail::ObstacleUnusedNotZero, 1)
        );
        assert_eq!(
            RequestObstacles::from_wire(&w, 9).unwrap_err().detail(),
            (Detail::TooManyObstacles, 9)
        );
        assert!(RequestObstacles::from_wire(&w, 2).is_ok());
        assert!(RequestObstacles::from_wire(&wire(&[]), 0)
            .unwrap()
            .is_empty());
    }

    fn any_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            any::<u32>().prop_map(f32::from_bits),
            -2.0f32..2.0,
            Just(0.0f32),
            Just(1e38f32),
        ]
    }

    fn any_obstacle() -> impl Strategy<Value = Obstacle> {
        (
            0u32..4,
            prop_oneof![Just(0u32), any::<u32>()],
            proptest::array::uniform3(any_f32()),
            proptest::array::uniform3(any_f32()),
            proptest::array::uniform4(any_f32()),
        )
            .prop_map(|(kind, pad, center, half_extents, rotation)| Obstacle {
                kind,
                _pad: if pad % 4 == 0 { pad } else { 0 },
                center,
                half_extents,
                rotation,
            })
    }

    proptest! {
        #[test]
        fn hostile_fields_never_panic(
            list in proptest::collection::vec(any_obstacle(), 0..=MAX_OBSTACLES),
            n in prop_oneof![0u32..=9, any::<u32>()],
        ) {
            let w = wire(&list);
            if let Ok(o) = RequestObstacles::from_wire(&w, n) {
                prop_assert!(o.len() <= MAX_OBSTACLES);
                let cap = Capsule::new(Vector::new(0.0, 0.0, 0.0), Vector::new(0.3, 0.0, 0.3), 0.05);
                for i in 0..o.len() {
                    let (lo, hi) = o.obstacle_aabb(i);
                    prop_assert!(lo.iter().chain(&hi).all(|v| v.is_finite()));
                    let _ = o.capsule_touches(i, &cap);
                    let _ = o.get(i).distance_to(&cap);
                }
            }
        }
    }
}

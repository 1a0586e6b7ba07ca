//! The table-and-barrier scene and collision queries (parry3d).
//!
//! Obstacles are boxes (parry `Cuboid`s) in the world (`base_link`) frame; the robot
//! is its capsules ([`Robot::capsules`]). parry3d 0.31 works in `f32` on glam types:
//! every geometric value crosses from the robot's `f64` world into parry through
//! the one function [`to_parry`].
//!
//! Exemptions: the pairs listed under `[[exempt]]` in the scene file are not
//! checked; the default exempts `base_link` vs `table` (the base stands on it).
//! Self-collision between the arm's own links is not checked.
//!
//! Request-time obstacles (boxes and spheres a controller sends with a plan
//! request) are validated in [`obstacles`]; [`ObstacleSet`] lets one state check
//! ([`state_hit`]) and one whole-arm segment check ([`sweep`]) run against
//! either set. [`recheck`] is a dense re-check by sampling and parry over the
//! robot's own capsules (any robot); [`independent`] is the UR3 re-check that
//! shares none of the product's kinematics, capsules, distances or motion
//! bound, which tests use on served paths; and
//! [`obstacle_spec`] parses `--obstacle box:…` / `sphere:…` arguments.

pub mod independent;
pub mod obstacle_spec;
pub mod obstacles;
pub mod recheck;
pub mod simd;
pub mod sweep;

use crate::robot::{CapsuleSegment, Robot, WorldCapsule};
use parry3d::math::{Pose, Vector};
use parry3d::query;
use parry3d::shape::{Capsule, Cuboid, Segment, Shape};
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;

/// The default scene, embedded so [`Scene::table_and_barrier`] works from any directory.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../configs/scene.toml");

/// The one nalgebra/f64 → parry (glam, f32) conversion point.
pub fn to_parry(p: [f64; 3]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

/// Distance (m) from the capsule `a–b` of radius `r` to `shape` at `pose`; 0
/// when they touch. Measured from the capsule's axis segment minus the radius:
/// parry 0.31's capsule–cuboid distance returns 0 for capsules a few
/// millimetres away from a box.
pub fn capsule_distance(a: [f64; 3], b: [f64; 3], r: f64, pose: &Pose, shape: &dyn Shape) -> f64 {
    let axis = Segment::new(to_parry(a), to_parry(b));
    query::distance(&Pose::IDENTITY, &axis, pose, shape)
        .map(|d| (d.distance as f64 - r).max(0.0))
        .unwrap_or(0.0)
}

/// Why a scene file could not be loaded.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene {path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// What the OS reported.
        message: String,
    },
    /// Not valid TOML, an unknown key, or a value of the wrong type.
    #[error("scene {path}: {message}; see configs/scene.toml for the format")]
    Parse {
        /// File path.
        path: String,
        /// What the TOML parser reported (names the key).
        message: String,
    },
    /// A value of the right type but not usable.
    #[error("scene {path}: `{key}` {why}")]
    BadValue {
        /// File path.
        path: String,
        /// The key, e.g. `obstacle[1].half_extents`.
        key: String,
        /// What is wrong and what is allowed.
        why: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    obstacle: Vec<ObstacleSpec>,
    #[serde(default)]
    exempt: Vec<ExemptSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleSpec {
    name: String,
    center: [f64; 3],
    half_extents: [f64; 3],
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct ExemptSpec {
    link: String,
    obstacle: String,
}

/// A box obstacle.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// Name (unique in the scene).
    pub name: String,
    /// Box centre (m, world).
    pub center: [f64; 3],
    /// Half extents (m).
    pub half_extents: [f64; 3],
    shape: Cuboid,
    pose: Pose,
}

impl Obstacle {
    /// Axis-aligned bounds `(min, max)` (m).
    pub fn aabb(&self) -> ([f64; 3], [f64; 3]) {
        let c = self.center;
        let h = self.half_extents;
        (
            [c[0] - h[0], c[1] - h[1], c[2] - h[2]],
            [c[0] + h[0], c[1] + h[1], c[2] + h[2]],
        )
    }
}

/// The result of checking one configuration.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigCheck {
    /// At least one capsule penetrates an obstacle (the deepest contact is reported).
    Colliding {
        /// Link of the capsule.
        link: String,
        /// Obstacle name.
        obstacle: String,
        /// Penetration depth (m, ≥ 0).
        depth: f64,
    },
    /// No contact; the smallest capsule–obstacle distance and where.
    Free {
        /// Minimum clearance (m).
        clearance: f64,
        /// Link of the closest capsule.
        link: String,
        /// The closest obstacle.
        obstacle: String,
    },
}

impl ConfigCheck {
    /// True for [`ConfigCheck::Colliding`].
    pub fn is_colliding(&self) -> bool {
        matches!(self, ConfigCheck::Colliding { .. })
    }
}

/// Where a joint-space segment was found in collision.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentHit {
    /// Position along the segment, 0 = `qa`, 1 = `qb`.
    pub fraction: f64,
    /// The configuration checked there.
    pub q: Vec<f64>,
    /// Link of the (inflated) capsule that hit.
    pub link: String,
    /// Obstacle hit.
    pub obstacle: String,
}

impl std::fmt::Display for SegmentHit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} hits {} at {:.3} of the segment",
            self.link, self.obstacle, self.fraction
        )
    }
}

/// A set of obstacles the whole-arm checks run against: the static [`Scene`] or a
/// request's [`obstacles::RequestObstacles`].
pub trait ObstacleSet {
    /// Number of obstacles.
    fn n_obstacles(&self) -> usize;
    /// Axis-aligned bounds `(min, max)` of obstacle `i` (m, world); must contain the
    /// obstacle's shape (a prefilter: disjoint bounds mean no contact).
    fn obstacle_aabb(&self, i: usize) -> ([f64; 3], [f64; 3]);
    /// Whether the world capsule touches obstacle `i` (exact parry test; true when
    /// parry cannot decide, to stay conservative).
    fn capsule_touches(&self, i: usize, capsule: &Capsule) -> bool;
    /// Whether capsule `capsule` of `robot` is not checked against obstacle `i`.
    fn exempt(&self, _robot: &Robot, _capsule: usize, _i: usize) -> bool {
        false
    }
}

/// Slack added to a capsule's bounding box before comparing it with an
/// obstacle's: far above the f32 rounding of the parry query it stands in for.
const AABB_SLACK_M: f64 = 1e-4;

/// Whether the capsule `seg` inflated by `inflate` touches obstacle `oi` of `obs`: the
/// bounding boxes first (most pairs stop there), then the parry query.
pub fn segment_touches<O: ObstacleSet + ?Sized>(
    obs: &O,
    seg: &CapsuleSegment,
    inflate: f64,
    oi: usize,
) -> bool {
    let (a, b, r) = seg;
    let rr = r + inflate;
    let pad = rr + AABB_SLACK_M;
    let (lo, hi) = obs.obstacle_aabb(oi);
    if (0..3).any(|k| a[k].min(b[k]) - pad > hi[k] || a[k].max(b[k]) + pad < lo[k]) {
        return false;
    }
    obs.capsule_touches(oi, &Capsule::new(to_parry(*a), to_parry(*b), rr as f32))
}

/// First (capsule, obstacle) contact of one arm state: capsule `c` (segment `segs[c]`)
/// inflated by `inflate(c)` against every obstacle `o` with `checked(c, o)`
/// ([`segment_touches`]). Allocates nothing.
pub fn state_hit<O: ObstacleSet + ?Sized>(
    obs: &O,
    segs: &[CapsuleSegment],
    inflate: impl Fn(usize) -> f64,
    mut checked: impl FnMut(usize, usize) -> bool,
) -> Option<(usize, usize)> {
    for (ci, seg) in segs.iter().enumerate() {
        let inf = inflate(ci);
        for oi in 0..obs.n_obstacles() {
            if checked(ci, oi) && segment_touches(obs, seg, inf, oi) {
                return Some((ci, oi));
            }
        }
    }
    None
}

impl ObstacleSet for Scene {
    fn n_obstacles(&self) -> usize {
        self.obstacles.len()
    }

    fn obstacle_aabb(&self, i: usize) -> ([f64; 3], [f64; 3]) {
        self.obstacles[i].aabb()
    }

    fn capsule_touches(&self, i: usize, capsule: &Capsule) -> bool {
        let o = &self.obstacles[i];
        query::intersection_test(&Pose::IDENTITY, capsule, &o.pose, &o.shape)
            .map(|r| r.intersecting)
            .unwrap_or(true) // unsupported pair: be conservative
    }

    fn exempt(&self, robot: &Robot, capsule: usize, i: usize) -> bool {
        self.is_exempt(robot.capsule_link(capsule), &self.obstacles[i].name)
    }
}

/// Obstacles plus exempt link/obstacle pairs.
#[derive(Debug, Clone)]
pub struct Scene {
    obstacles: Vec<Obstacle>,
    exempt: Vec<(String, String)>,
}

impl Scene {
    /// The embedded default: the table (top at z = 0) and the barrier.
    pub fn table_and_barrier() -> Scene {
        Scene::from_toml_str(DEFAULT_SCENE_TOML, "<embedded scene.toml>")
            .expect("embedded scene.toml is valid")
    }

    /// Reads a scene file.
    pub fn from_toml_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Scene::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses scene TOML (`path` names the source in messages).
    pub fn from_toml_str(text: &str, path: &str) -> Result<Scene, SceneError> {
        let f: SceneFile = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        let bad = |key: String, why: &str| SceneError::BadValue {
            path: path.into(),
            key,
            why: why.into(),
        };
        let mut obstacles: Vec<Obstacle> = Vec::new();
        for (i, o) in f.obstacle.into_iter().enumerate() {
            if o.name.is_empty() || obstacles.iter().any(|p| p.name == o.name) {
                return Err(bad(
                    format!("obstacle[{i}].name"),
                    "must be a non-empty name used once",
                ));
            }
            if !o.center.iter().all(|v| v.is_finite()) {
                return Err(bad(format!("obstacle[{i}].center"), "must be finite"));
            }
            if !o.half_extents.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(bad(
                    format!("obstacle[{i}].half_extents"),
                    "must be finite and positive (metres)",
                ));
            }
            let c = to_parry(o.center);
            obstacles.push(Obstacle {
                shape: Cuboid::new(to_parry(o.half_extents)),
                pose: Pose::translation(c.x, c.y, c.z),
                name: o.name,
                center: o.center,
                half_extents: o.half_extents,
            });
        }
        let mut exempt = Vec::new();
        for (i, e) in f.exempt.iter().enumerate() {
            if !obstacles.iter().any(|o| o.name == e.obstacle) {
                return Err(bad(
                    format!("exempt[{i}].obstacle"),
                    "must name an obstacle of this scene",
                ));
            }
            exempt.push((e.link.clone(), e.obstacle.clone()));
        }
        Ok(Scene { obstacles, exempt })
    }

    /// The obstacles, in file order.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Link/obstacle pairs not checked.
    pub fn exempt_pairs(&self) -> &[(String, String)] {
        &self.exempt
    }

    fn is_exempt(&self, link: &str, obstacle: &str) -> bool {
        self.exempt.iter().any(|(l, o)| l == link && o == obstacle)
    }

    fn capsule_shape(c: &WorldCapsule, inflate: f64) -> Capsule {
        Capsule::new(to_parry(c.a), to_parry(c.b), (c.radius + inflate) as f32)
    }

    /// Classifies one configuration (capsules vs obstacles, exemptions skipped).
    ///
    /// # Panics
    /// If `q.len() != robot.dof()`; validate user input with [`Robot::check_limits`].
    pub fn check(&self, robot: &Robot, q: &[f64]) -> ConfigCheck {
        let id = Pose::IDENTITY;
        let mut deepest: Option<(f64, usize, usize)> = None;
        let mut closest: Option<(f64, usize, usize)> = None;
        let caps = robot.capsules(q);
        for (ci, c) in caps.iter().enumerate() {
            let shape = Self::capsule_shape(c, 0.0);
            for (oi, o) in self.obstacles.iter().enumerate() {
                if self.is_exempt(&c.link, &o.name) {
                    continue;
                }
                let d = capsule_distance(c.a, c.b, c.radius, &o.pose, &o.shape);
                if d > 0.0 {
                    if closest.is_none_or(|(b, _, _)| d < b) {
                        closest = Some((d, ci, oi));
                    }
                    continue;
                }
                let depth = query::contact(&id, &shape, &o.pose, &o.shape, 0.0)
                    .ok()
                    .flatten()
                    .map(|k| (-k.dist as f64).max(0.0))
                    .unwrap_or(0.0);
                if deepest.is_none_or(|(b, _, _)| depth > b) {
                    deepest = Some((depth, ci, oi));
                }
            }
        }
        match (deepest, closest) {
            (Some((depth, ci, oi)), _) => ConfigCheck::Colliding {
                link: caps[ci].link.clone(),
                obstacle: self.obstacles[oi].name.clone(),
                depth,
            },
            (None, Some((clearance, ci, oi))) => ConfigCheck::Free {
                clearance,
                link: caps[ci].link.clone(),
                obstacle: self.obstacles[oi].name.clone(),
            },
            (None, None) => ConfigCheck::Free {
                clearance: f64::INFINITY,
                link: String::new(),
                obstacle: String::new(),
            },
        }
    }

    /// `checked[c * n_obstacles + o]`: whether capsule `c` is tested against obstacle `o`.
    pub fn pair_mask(&self, robot: &Robot) -> Vec<bool> {
        (0..robot.n_capsules())
            .flat_map(|c| {
                self.obstacles
                    .iter()
                    .map(move |o| !self.is_exempt(robot.capsule_link(c), &o.name))
            })
            .collect()
    }

    /// Checks the straight joint-space segment `qa → qb` conservatively.
    ///
    /// With `D = robot.max_point_displacement(qa, qb)` (an upper bound on the path length
    /// of every capsule point), the segment is checked at `n = ⌈D / margin⌉` equal steps
    /// (both ends included) with every capsule inflated by `margin`. Between two checked
    /// states no point moves more than `D / n ≤ margin`, so every intermediate capsule
    /// lies inside the inflated capsules of the nearest checked state: if no inflated
    /// state touches an obstacle, the whole swept volume is free. The price is that
    /// configurations closer than `margin` to an obstacle count as colliding.
    ///
    /// `margin` must be positive (a non-positive or NaN margin is treated as 1 mm).
    pub fn segment_free(
        &self,
        robot: &Robot,
        qa: &[f64],
        qb: &[f64],
        margin: f64,
    ) -> Result<(), SegmentHit> {
        let margin = if margin.is_finite() && margin > 0.0 {
            margin
        } else {
            1e-3
        };
        let d = robot.max_point_displacement(qa, qb);
        let n = ((d / margin).ceil() as usize).max(1);
        let mask = self.pair_mask(robot);
        let mut segs = Vec::with_capacity(robot.n_capsules());
        let mut q = vec![0.0; qa.len()];
        for i in 0..=n {
            let s = i as f64 / n as f64;
            for (k, v) in q.iter_mut().enumerate() {
                *v = qa[k] + s * (qb[k] - qa[k]);
            }
            robot.capsule_segments_into(&q, &mut segs);
            let no = self.obstacles.len();
            if let Some((ci, oi)) = state_hit(self, &segs, |_| margin, |c, o| mask[c * no + o]) {
                return Err(SegmentHit {
                    fraction: s,
                    q: q.clone(),
                    link: robot.capsule_link(ci).to_string(),
                    obstacle: self.obstacles[oi].name.clone(),
                });
            }
        }
        Ok(())
    }

    /// True if a world capsule (segment `a`–`b`, `radius`) touches any obstacle
    /// (no exemptions: used for tool sweep bounds).
    pub fn capsule_hits(&self, a: [f64; 3], b: [f64; 3], radius: f64) -> bool {
        let shape = Capsule::new(to_parry(a), to_parry(b), radius as f32);
        // Bounding-box prefilter: exact-safe (disjoint boxes cannot intersect)
        // and ~100× cheaper than the parry query; most service edges pass here.
        let cmin: [f64; 3] = std::array::from_fn(|k| a[k].min(b[k]) - radius);
        let cmax: [f64; 3] = std::array::from_fn(|k| a[k].max(b[k]) + radius);
        self.obstacles.iter().any(|o| {
            let (lo, hi) = o.aabb();
            if (0..3).any(|k| cmin[k] > hi[k] || cmax[k] < lo[k]) {
                return false;
            }
            query::intersection_test(&Pose::IDENTITY, &shape, &o.pose, &o.shape)
                .map(|r| r.intersecting)
                .unwrap_or(true)
        })
    }

    /// A fingerprint of the obstacles and exemptions: files store it beside
    /// results computed against this scene, so a service with another scene
    /// does not trust them.
    pub fn digest(&self) -> [u8; 32] {
        let mut b = Vec::new();
        for o in &self.obstacles {
            b.extend(o.name.as_bytes());
            b.push(0);
            for v in o.center.iter().chain(&o.half_extents) {
                b.extend(v.to_le_bytes());
            }
        }
        for (l, o) in &self.exempt {
            b.extend(l.as_bytes());
            b.push(0);
            b.extend(o.as_bytes());
            b.push(0);
        }
        crate::graph::file::fingerprint(&b)
    }

    /// True if the axis-aligned box `[min, max]` touches any obstacle (no exemptions).
    pub fn aabb_hits(&self, min: [f64; 3], max: [f64; 3]) -> bool {
        self.obstacles.iter().any(|o| {
            let (lo, hi) = o.aabb();
            (0..3).all(|k| min[k] <= hi[k] && max[k] >= lo[k])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capsule_a_millimetre_from_a_box_is_not_touching() {
        // parry's own capsule–cuboid distance answers 0 here.
        let (a, b, r) = (
            [0.258037, -0.090005, 0.287899],
            [0.258037, -0.090005, 0.247899],
            0.02,
        );
        let c = [0.24611251, -0.11212872, 0.20685641];
        let cube = Cuboid::new(Vector::splat(0.02));
        let d = capsule_distance(a, b, r, &Pose::from_translation(to_parry(c)), &cube);
        // By hand: x inside the box, dy = 2.124 mm, dz = 21.04 mm from the bottom end.
        let hand = (0.002124f64.hypot(0.247899 - (c[2] + 0.02))) - r;
        assert!((d - hand).abs() < 2e-5, "{d} vs {hand}");
        assert!(d > 1e-3);
    }

    #[test]
    fn bad_scene_files_name_the_key() {
        let e = Scene::from_toml_str(
            "[[obstacle]]\nname='a'\ncenter=[0,0,0]\nhalf_extents=[1,1,1]\ncolour='red'\n",
            "t",
        )
        .unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = Scene::from_toml_str(
            "[[obstacle]]\nname='a'\ncenter=[0,0,0]\nhalf_extents=[1,-1,1]\n",
            "t",
        )
        .unwrap_err();
        assert!(
            matches!(&e, SceneError::BadValue { key, .. } if key == "obstacle[0].half_extents")
        );
        let e = Scene::from_toml_str(
            "[[obstacle]]\nname='a'\ncenter=[0,0,0]\nhalf_extents=[1,1,1]\n[[exempt]]\nlink='x'\nobstacle='b'\n",
            "t",
        )
        .unwrap_err();
        assert!(matches!(&e, SceneError::BadValue { key, .. } if key == "exempt[0].obstacle"));
    }

    #[test]
    fn capsule_and_aabb_queries() {
        let s = Scene::table_and_barrier();
        assert!(s.capsule_hits([0.3, 0.0, 0.3], [0.3, 0.0, 0.1], 0.01)); // into the barrier
        assert!(!s.capsule_hits([0.3, 0.2, 0.3], [0.3, 0.2, 0.1], 0.01));
        assert!(s.capsule_hits([0.3, 0.2, 0.05], [0.3, 0.3, 0.05], 0.06)); // table
        assert!(s.aabb_hits([0.25, -0.1, 0.1], [0.35, 0.1, 0.2]));
        assert!(!s.aabb_hits([0.25, 0.1, 0.1], [0.35, 0.2, 0.2]));
    }
}

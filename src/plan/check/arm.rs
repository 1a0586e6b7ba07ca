//! The whole-arm bounds stored per edge of a `.sonn` file, computed at
//! export and read by [`super::SceneCheck`]: per capsule a box holding the
//! capsule along the edge (the module doc of [`super`], *Bounds*), per edge
//! whether the whole arm is free of the static scene, and the digest of the
//! robot and scene they were computed for.

use rayon::prelude::*;

use crate::graph::file::Aabb;
use crate::robot::Robot;
use crate::scene::Scene;

/// Margin added to every stored sweep radius and box for rounding them to f32 (metres).
pub const F32_MARGIN_M: f64 = 1e-5;
/// Margin of the exact whole-arm check stored per edge at export (metres).
pub const ARM_MARGIN_M: f64 = 0.002;
/// Target tool/arm motion between the samples of an edge's swept boxes (metres).
pub const ARM_STEP_M: f64 = 0.005;
/// Most samples per edge for the swept boxes.
pub const ARM_MAX_SAMPLES: usize = 64;

/// The fingerprint of a robot's collision model and a scene, stored with the
/// per-edge whole-arm results (a service with another scene or robot does
/// not trust them).
pub fn arm_digest(robot: &Robot, scene: &Scene) -> [u8; 32] {
    let mut b = Vec::new();
    b.extend(scene.digest());
    let mut segs = Vec::new();
    // The capsules at two configurations and the reach pin the collision model.
    for q in [vec![0.0; robot.dof()], vec![0.5; robot.dof()]] {
        robot.capsule_segments_into(&q, &mut segs);
        for (a, c, r) in &segs {
            for v in a.iter().chain(c).chain([r]) {
                b.extend(v.to_le_bytes());
            }
        }
    }
    for r in robot.joint_reach() {
        b.extend(r.to_le_bytes());
    }
    b.extend(ARM_MARGIN_M.to_le_bytes());
    crate::graph::file::fingerprint(&b)
}

#[inline]
fn capsule_box(a: &[f64; 3], b: &[f64; 3], r: f64) -> [f64; 6] {
    [
        a[0].min(b[0]) - r,
        a[1].min(b[1]) - r,
        a[2].min(b[2]) - r,
        a[0].max(b[0]) + r,
        a[1].max(b[1]) + r,
        a[2].max(b[2]) + r,
    ]
}

/// Per capsule, a box holding the capsule at every configuration of the
/// straight joint segment `qa → qb` (see the module doc of [`super`]),
/// rounded outward to f32.
pub fn swept_boxes(robot: &Robot, qa: &[f64], qb: &[f64]) -> Vec<Aabb> {
    let total = robot.max_point_displacement(qa, qb);
    let k = ((total / ARM_STEP_M).ceil() as usize).clamp(1, ARM_MAX_SAMPLES);
    let nc = robot.n_capsules();
    let mut acc = vec![
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY
        ];
        nc
    ];
    let mut segs = Vec::with_capacity(nc);
    let lerp = |s: f64| -> Vec<f64> { qa.iter().zip(qb).map(|(a, b)| a + s * (b - a)).collect() };
    let mut prev = qa.to_vec();
    for i in 1..=k {
        let q = lerp(i as f64 / k as f64);
        // Every configuration between samples i-1 and i is within `d` of sample i-1.
        let d = robot.max_point_displacement(&prev, &q);
        robot.capsule_segments_into(&prev, &mut segs);
        for (c, (a, b, r)) in segs.iter().enumerate() {
            let x = capsule_box(a, b, r + d);
            for j in 0..3 {
                acc[c][j] = acc[c][j].min(x[j]);
                acc[c][j + 3] = acc[c][j + 3].max(x[j + 3]);
            }
        }
        prev = q;
    }
    let m = F32_MARGIN_M;
    acc.iter()
        .map(|x| {
            std::array::from_fn(|j| {
                if j < 3 {
                    (x[j] - m) as f32
                } else {
                    (x[j] + m) as f32
                }
            })
        })
        .collect()
}

/// Whether any capsule's box meets an obstacle it is checked against (`mask`
/// from [`Scene::pair_mask`]). Box against box: exact for the bound.
#[inline]
pub(super) fn boxes_hit(scene: &Scene, boxes: &[Aabb], mask: &[bool]) -> bool {
    let no = scene.obstacles().len();
    for (c, x) in boxes.iter().enumerate() {
        for (o, ob) in scene.obstacles().iter().enumerate() {
            if !mask[c * no + o] {
                continue;
            }
            let (lo, hi) = ob.aabb();
            if (0..3).all(|k| x[k] as f64 <= hi[k] && x[k + 3] as f64 >= lo[k]) {
                return true;
            }
        }
    }
    false
}

/// The whole-arm sections of an edge list: swept boxes (`m × capsules`) and
/// the free flags against `scene`. Parallel over edges (export time).
pub fn arm_sections(
    robot: &Robot,
    scene: &Scene,
    weights: &[f64],
    dof: usize,
    edges: &[[u32; 2]],
) -> (Vec<Aabb>, Vec<u8>) {
    let mask = scene.pair_mask(robot);
    let per: Vec<(Vec<Aabb>, u8)> = edges
        .par_iter()
        .map(|&[a, b]| {
            let qa = &weights[a as usize * dof..(a as usize + 1) * dof];
            let qb = &weights[b as usize * dof..(b as usize + 1) * dof];
            let boxes = swept_boxes(robot, qa, qb);
            let free = !boxes_hit(scene, &boxes, &mask)
                || scene.segment_free(robot, qa, qb, ARM_MARGIN_M).is_ok();
            (boxes, free as u8)
        })
        .collect();
    let mut boxes = Vec::with_capacity(edges.len() * robot.n_capsules());
    let mut flags = Vec::with_capacity(edges.len());
    for (b, f) in per {
        boxes.extend(b);
        flags.push(f);
    }
    (boxes, flags)
}

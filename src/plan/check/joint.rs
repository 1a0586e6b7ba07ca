//! [`JointBoxes`]: boxes in joint space as the collision model, for tests and
//! JSON graphs (no robot, no scene).

use sonnplan_ipc::MAX_DOF;

use super::{CheckError, MotionCheck};
use crate::graph::GraphFile;
use crate::plan::search::Exclusion;

/// An axis-aligned box in joint space (stand-in collision model).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct JointBox {
    /// Lower corner (rad).
    pub lo: Vec<f32>,
    /// Upper corner (rad).
    pub hi: Vec<f32>,
}

/// Boxes in joint space; a segment collides if it passes through one (exact slab test).
#[derive(Debug, Clone, Default)]
pub struct JointBoxes {
    boxes: Vec<([f64; MAX_DOF], [f64; MAX_DOF])>,
}

impl JointBoxes {
    /// From config boxes (entries beyond `MAX_DOF` are ignored; missing ones are unbounded).
    pub fn new(boxes: &[JointBox]) -> Self {
        let boxes = boxes
            .iter()
            .map(|b| {
                let mut lo = [f64::NEG_INFINITY; MAX_DOF];
                let mut hi = [f64::INFINITY; MAX_DOF];
                for (d, s) in lo.iter_mut().zip(&b.lo) {
                    *d = *s as f64;
                }
                for (d, s) in hi.iter_mut().zip(&b.hi) {
                    *d = *s as f64;
                }
                (lo, hi)
            })
            .collect();
        Self { boxes }
    }

    fn hit(&self, a: &[f64], b: &[f64]) -> bool {
        self.hit_grown(a, b, 0.0)
    }

    /// Whether `a → b` meets a box grown by `g` (rad) on every side.
    fn hit_grown(&self, a: &[f64], b: &[f64], g: f64) -> bool {
        'boxes: for (lo, hi) in &self.boxes {
            let (lo, hi): ([f64; MAX_DOF], [f64; MAX_DOF]) = (
                std::array::from_fn(|j| lo[j] - g),
                std::array::from_fn(|j| hi[j] + g),
            );
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            for j in 0..a.len() {
                let d = b[j] - a[j];
                if d.abs() < 1e-12 {
                    if a[j] < lo[j] || a[j] > hi[j] {
                        continue 'boxes;
                    }
                } else {
                    let (mut ta, mut tb) = ((lo[j] - a[j]) / d, (hi[j] - a[j]) / d);
                    if ta > tb {
                        std::mem::swap(&mut ta, &mut tb);
                    }
                    t0 = t0.max(ta);
                    t1 = t1.min(tb);
                    if t0 > t1 {
                        continue 'boxes;
                    }
                }
            }
            return true;
        }
        false
    }
}

impl MotionCheck for JointBoxes {
    fn attach(&mut self, _: &GraphFile, _: &mut Exclusion) -> Result<(), CheckError> {
        Ok(())
    }
    fn config_free(&mut self, q: &[f64]) -> Result<(), u32> {
        if self.hit(q, q) {
            Err(0)
        } else {
            Ok(())
        }
    }
    fn segment_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        if self.hit(qa, qb) {
            Err(0)
        } else {
            Ok(())
        }
    }
    /// With the blends' joint reach of 1 m/rad ([`crate::plan::timing::Limits`]
    /// without a robot), `extra_m` bounds every joint's distance (rad) from
    /// the segment: the boxes grown by it.
    fn shortcut_free_within(&mut self, qa: &[f64], qb: &[f64], extra_m: f64) -> Result<(), u32> {
        if self.hit_grown(qa, qb, extra_m.max(0.0)) {
            Err(0)
        } else {
            Ok(())
        }
    }
    fn edge_free(&mut self, file: &GraphFile, e: u32) -> bool {
        let [a, b] = file.edges()[e as usize];
        let (wa, wb) = (file.weight_f32(a as usize), file.weight_f32(b as usize));
        let mut qa = [0f64; MAX_DOF];
        let mut qb = [0f64; MAX_DOF];
        let d = wa.len().min(MAX_DOF);
        for j in 0..d {
            qa[j] = wa[j] as f64;
            qb[j] = wb[j] as f64;
        }
        !self.hit(&qa[..d], &qb[..d])
    }
}

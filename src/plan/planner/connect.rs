//! How a request's ends join the roadmap: the nearest neuron within the snap
//! distance, the nearest of the neurons within [`REACH_RADIUS`], or a bridge
//! ([`crate::plan::bridge`]); and the refusal when none does.

use std::time::Instant;

use sonnplan_ipc::{Detail, PlanRequest, Status, MAX_DOF};

use super::{Planner, BRIDGE_ROOTS, REACH_RADIUS};
use crate::plan::bridge::{BridgeFail, Region, NO_NEURON};
use crate::plan::check::MotionCheck;
use crate::plan::request::Refusal;

impl<C: MotionCheck> Planner<C> {
    /// How `q` joins the roadmap: the nearest neuron within the snap distance
    /// if its segment is free, else the nearest of the [`super::REACH_CANDIDATES`]
    /// within [`REACH_RADIUS`] whose segment is free, else a bridge grown
    /// until `until` (its path in `self.bridge.path()`, `q` first).
    pub(super) fn connect(
        &mut self,
        q: &[f64],
        end: End,
        seed: u64,
        until: Instant,
    ) -> Result<Joined, ConnectError> {
        let to_neuron = matches!(end, End::Start);
        let first = self
            .file
            .view()
            .nearest_within(q, self.snap)
            .map(|(i, _)| i);
        if let Some(i) = first {
            if self.segment_to(q, i as u32, to_neuron) {
                return Ok(Joined::Direct(i as u32));
            }
        }
        if self.checker.config_free(q).is_err() {
            // `q` itself collides: no other neuron helps.
            return Err(ConnectError::Collides);
        }
        let n = self
            .file
            .view()
            .k_nearest_within(q, REACH_RADIUS, &mut self.near);
        for k in 0..n {
            let i = self.near[k].0;
            if Some(i) != first && self.segment_to(q, i as u32, to_neuron) {
                return Ok(Joined::Direct(i as u32));
            }
        }
        if self.bridge.max_nodes() == 0 {
            return Err(if n == 0 {
                ConnectError::TooFar
            } else {
                ConnectError::SegmentsCollide
            });
        }
        self.bridge.clear();
        self.bridge.add_root(false, q, NO_NEURON);
        let mut w = [0f64; MAX_DOF];
        for &(i, _) in &self.near[..n.min(BRIDGE_ROOTS)] {
            for (d, s) in w.iter_mut().zip(self.file.weight_f32(i)) {
                *d = *s as f64;
            }
            self.bridge.add_root(true, &w[..q.len()], i as u32);
        }
        let region = Region {
            view: self.file.view(),
            radius: REACH_RADIUS,
        };
        match self
            .bridge
            .run(&mut self.checker, Some(region), seed, until)
        {
            Ok(m) => {
                self.bridge_nodes += m.nodes as u32;
                Ok(Joined::Bridged(m.tag))
            }
            Err(f) => Err(ConnectError::Bridge(f)),
        }
    }

    pub(super) fn segment_to(&mut self, q: &[f64], i: u32, to_neuron: bool) -> bool {
        let dof = q.len();
        let mut w = [0f64; MAX_DOF];
        for (d, s) in w.iter_mut().zip(self.file.weight_f32(i as usize)) {
            *d = *s as f64;
        }
        let r = if to_neuron {
            self.checker.segment_free(q, &w[..dof])
        } else {
            self.checker.segment_free(&w[..dof], q)
        };
        r.is_ok()
    }

    /// The refusal when connecting `end` failed with `e`, in the order: start
    /// in collision, goal in collision, the failed connection.
    pub(super) fn ends_refusal(
        &mut self,
        s: &[f64],
        g: &[f64],
        end: End,
        e: ConnectError,
    ) -> Refusal {
        if let Err(i) = self.checker.config_free(s) {
            return (Status::InCollision, Detail::StartInCollision, i);
        }
        if let Err(i) = self.checker.config_free(g) {
            return (Status::InCollision, Detail::GoalInCollision, i);
        }
        let unreachable = match end {
            End::Start => Status::StartUnreachable,
            End::Goal => Status::GoalUnreachable,
        };
        match (end, e) {
            (_, ConnectError::TooFar) => (unreachable, Detail::None, 0),
            (_, ConnectError::Bridge(BridgeFail::Deadline)) => {
                (unreachable, Detail::BridgeDeadline, 0)
            }
            (_, ConnectError::Bridge(BridgeFail::Exhausted | BridgeFail::NoRoot)) => {
                (unreachable, Detail::BridgeExhausted, 0)
            }
            // Not reached: `connect` found `q` free (the ends were checked above).
            (End::Start, ConnectError::Collides | ConnectError::SegmentsCollide) => {
                (Status::InCollision, Detail::StartSegmentCollides, 0)
            }
            (End::Goal, ConnectError::Collides | ConnectError::SegmentsCollide) => {
                (Status::InCollision, Detail::GoalSegmentCollides, 0)
            }
        }
    }
}

pub(super) enum ConnectError {
    /// No neuron within [`REACH_RADIUS`] (and no bridge).
    TooFar,
    /// The end itself collides.
    Collides,
    /// Every straight segment to a near neuron collides (and no bridge).
    SegmentsCollide,
    /// The bridge found no way.
    Bridge(BridgeFail),
}

/// How an end joined the roadmap: at which neuron, and whether by a bridge.
#[derive(Clone, Copy)]
pub(super) enum Joined {
    Direct(u32),
    Bridged(u32),
}

impl Joined {
    pub(super) fn neuron(self) -> u32 {
        match self {
            Joined::Direct(i) | Joined::Bridged(i) => i,
        }
    }
}

/// A bridge seed from the request's ends (their bits): the same request
/// grows the same bridge, whatever was asked before.
pub(super) fn request_seed(req: &PlanRequest) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for v in req.start.iter().chain(&req.goal) {
        h = (h ^ v.to_bits() as u64).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Which end of a request a connection was for.
#[derive(Clone, Copy)]
pub(super) enum End {
    Start,
    Goal,
}

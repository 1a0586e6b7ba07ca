//! The in-memory data set.

use thiserror::Error;

/// Why a trajectory could not be added to a [`Dataset`].
#[derive(Debug, Error, PartialEq)]
pub enum DatasetError {
    /// The trajectory has no samples; every trajectory needs at least one.
    #[error("trajectory {index} is empty: every trajectory needs at least one sample")]
    EmptyTrajectory {
        /// Index the trajectory would have had.
        index: usize,
    },
    /// The flat sample buffer is not a whole number of `dof`-long vectors.
    #[error("trajectory {index} has {len} values, not a multiple of dof = {dof}")]
    Ragged {
        /// Index the trajectory would have had.
        index: usize,
        /// Number of values given.
        len: usize,
        /// Expected joint count.
        dof: usize,
    },
    /// A value is NaN or infinite.
    #[error("trajectory {index}, step {step}, joint {joint} is not finite ({value})")]
    NotFinite {
        /// Trajectory index.
        index: usize,
        /// Step inside the trajectory.
        step: usize,
        /// Joint index.
        joint: usize,
        /// The offending value.
        value: f64,
    },
}

/// An ordered list of trajectories of `dof`-dimensional joint vectors (radians).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Dataset {
    dof: usize,
    /// All samples, flat, `n_samples × dof`.
    samples: Vec<f64>,
    /// Sample index where each trajectory starts, plus `n_samples` at the end.
    starts: Vec<usize>,
}

/// One sample as the trainer sees it.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Trajectory index.
    pub trajectory: usize,
    /// Step inside the trajectory (0 = first).
    pub step: usize,
    /// The joint vector.
    pub q: &'a [f64],
}

impl Sample<'_> {
    /// True for the first sample of a trajectory (context models reset here).
    pub fn is_trajectory_start(&self) -> bool {
        self.step == 0
    }
}

impl Dataset {
    /// An empty data set of `dof` joints.
    pub fn new(dof: usize) -> Self {
        assert!(dof > 0, "dof must be positive");
        Dataset {
            dof,
            samples: Vec::new(),
            starts: vec![0],
        }
    }

    /// Appends one trajectory given as flat `len × dof` values.
    pub fn push_trajectory(&mut self, flat: &[f64]) -> Result<(), DatasetError> {
        let index = self.n_trajectories();
        if flat.is_empty() {
            return Err(DatasetError::EmptyTrajectory { index });
        }
        if !flat.len().is_multiple_of(self.dof) {
            return Err(DatasetError::Ragged {
                index,
                len: flat.len(),
                dof: self.dof,
            });
        }
        if let Some(k) = flat.iter().position(|v| !v.is_finite()) {
            return Err(DatasetError::NotFinite {
                index,
                step: k / self.dof,
                joint: k % self.dof,
                value: flat[k],
            });
        }
        self.samples.extend_from_slice(flat);
        self.starts.push(self.samples.len() / self.dof);
        Ok(())
    }

    /// Builds a data set from trajectories of joint vectors.
    pub fn from_trajectories(
        dof: usize,
        trajectories: &[Vec<Vec<f64>>],
    ) -> Result<Self, DatasetError> {
        let mut d = Dataset::new(dof);
        for (index, t) in trajectories.iter().enumerate() {
            if let Some(q) = t.iter().find(|q| q.len() != dof) {
                return Err(DatasetError::Ragged {
                    index,
                    len: q.len(),
                    dof,
                });
            }
            let flat: Vec<f64> = t.iter().flatten().copied().collect();
            d.push_trajectory(&flat)?;
        }
        Ok(d)
    }

    /// Number of joints per sample.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of trajectories.
    pub fn n_trajectories(&self) -> usize {
        self.starts.len() - 1
    }

    /// Total number of samples (`N` in the spec: one training run).
    pub fn n_samples(&self) -> usize {
        self.samples.len() / self.dof
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// All samples, flat (`n_samples × dof`).
    pub fn flat(&self) -> &[f64] {
        &self.samples
    }

    /// Sample `k` (global index).
    pub fn sample(&self, k: usize) -> &[f64] {
        &self.samples[k * self.dof..(k + 1) * self.dof]
    }

    /// Trajectory `i`, flat (`len × dof`).
    pub fn trajectory(&self, i: usize) -> &[f64] {
        &self.samples[self.starts[i] * self.dof..self.starts[i + 1] * self.dof]
    }

    /// Number of samples in trajectory `i`.
    pub fn trajectory_len(&self, i: usize) -> usize {
        self.starts[i + 1] - self.starts[i]
    }

    /// Trajectory `i` as a list of joint vectors.
    pub fn trajectory_points(&self, i: usize) -> impl Iterator<Item = &[f64]> {
        self.trajectory(i).chunks_exact(self.dof)
    }

    /// Every sample in presentation order (trajectories in file order, steps in order).
    pub fn iter(&self) -> impl Iterator<Item = Sample<'_>> {
        (0..self.n_trajectories()).flat_map(move |t| {
            self.trajectory(t)
                .chunks_exact(self.dof)
                .enumerate()
                .map(move |(step, q)| Sample {
                    trajectory: t,
                    step,
                    q,
                })
        })
    }

    /// A new data set made of the trajectories whose indices are given, in that order.
    pub fn select(&self, indices: &[usize]) -> Dataset {
        let mut d = Dataset::new(self.dof);
        for &i in indices {
            d.push_trajectory(self.trajectory(i))
                .expect("trajectories of a valid data set are valid");
        }
        d
    }

    /// A 64-bit FNV-1a digest of dof and all sample bits: identifies the data a model saw.
    pub fn digest(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for b in bytes {
                h ^= *b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        eat(&(self.dof as u64).to_le_bytes());
        for s in &self.starts {
            eat(&(*s as u64).to_le_bytes());
        }
        for v in &self.samples {
            eat(&v.to_bits().to_le_bytes());
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_and_iterate_in_order() {
        let mut d = Dataset::new(2);
        d.push_trajectory(&[0.0, 1.0, 2.0, 3.0]).unwrap();
        d.push_trajectory(&[4.0, 5.0]).unwrap();
        assert_eq!(d.n_trajectories(), 2);
        assert_eq!(d.n_samples(), 3);
        let v: Vec<(usize, usize, f64)> =
            d.iter().map(|s| (s.trajectory, s.step, s.q[0])).collect();
        assert_eq!(v, vec![(0, 0, 0.0), (0, 1, 2.0), (1, 0, 4.0)]);
        assert_eq!(d.trajectory_len(1), 1);
    }

    #[test]
    fn rejects_bad_trajectories() {
        let mut d = Dataset::new(2);
        assert_eq!(
            d.push_trajectory(&[]),
            Err(DatasetError::EmptyTrajectory { index: 0 })
        );
        assert!(matches!(
            d.push_trajectory(&[1.0, 2.0, 3.0]),
            Err(DatasetError::Ragged { len: 3, .. })
        ));
        assert!(matches!(
            d.push_trajectory(&[1.0, f64::NAN]),
            Err(DatasetError::NotFinite {
                step: 0,
                joint: 1,
                ..
            })
        ));
        assert!(d.is_empty());
    }

    #[test]
    fn digest_changes_with_data() {
        let a = Dataset::from_trajectories(1, &[vec![vec![1.0], vec![2.0]]]).unwrap();
        let b = Dataset::from_trajectories(1, &[vec![vec![1.0]], vec![vec![2.0]]]).unwrap();
        assert_ne!(a.digest(), b.digest());
        assert_eq!(a.digest(), a.clone().digest());
    }
}

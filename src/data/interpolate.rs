//! Densifying trajectories by midpoint insertion.

use super::Dataset;

/// Inserts the midpoint between every two consecutive samples, `passes` times:
/// a trajectory of `L` samples becomes `2L − 1` per pass (`4L − 3` after two).
/// Trajectory boundaries are respected; one-sample trajectories stay as they are.
pub fn interpolate(data: &Dataset, passes: u32) -> Dataset {
    let dof = data.dof();
    let mut cur = data.clone();
    for _ in 0..passes {
        let mut next = Dataset::new(dof);
        for t in 0..cur.n_trajectories() {
            let pts: Vec<&[f64]> = cur.trajectory_points(t).collect();
            let mut flat = Vec::with_capacity((2 * pts.len()).saturating_sub(1) * dof);
            for (k, q) in pts.iter().enumerate() {
                if k > 0 {
                    let p = pts[k - 1];
                    flat.extend(p.iter().zip(q.iter()).map(|(a, b)| 0.5 * (a + b)));
                }
                flat.extend_from_slice(q);
            }
            next.push_trajectory(&flat)
                .expect("midpoints of finite samples are finite");
        }
        cur = next;
    }
    cur
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_and_midpoints() {
        let d = Dataset::from_trajectories(
            1,
            &[vec![vec![0.0], vec![1.0], vec![3.0]], vec![vec![5.0]]],
        )
        .unwrap();
        let once = interpolate(&d, 1);
        assert_eq!(once.trajectory(0), &[0.0, 0.5, 1.0, 2.0, 3.0]);
        assert_eq!(once.trajectory(1), &[5.0]);
        let twice = interpolate(&d, 2);
        assert_eq!(twice.trajectory_len(0), 4 * 3 - 3);
        assert_eq!(interpolate(&d, 0), d);
    }
}

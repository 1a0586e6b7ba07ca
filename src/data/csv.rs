//! Trajectory CSV: the interchange format for training data.
//!
//! ```text
//! trajectory,step,q0,q1,q2,q3,q4,q5
//! 0,0,0.1,-1.2,1.3,-1.7,-1.57,0.0
//! 0,1,...
//! 1,0,...
//! ```
//!
//! One row per sample, joint values in radians. Rows of one trajectory are
//! contiguous and its steps run 0, 1, 2, … in order; trajectory ids are
//! non-negative integers, each used for one block only (they need not be
//! consecutive; the data set numbers trajectories in file order). Empty lines are
//! skipped. Values are written with Rust's shortest round-trip formatting, so a
//! write/read cycle is lossless.

use super::Dataset;
use crate::robot::Robot;
use std::io::Write;
use std::path::Path;
use thiserror::Error;

/// Why a trajectory CSV could not be read or written. Line numbers are 1-based.
#[derive(Debug, Error, PartialEq)]
pub enum CsvError {
    /// The file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// What the OS reported.
        message: String,
    },
    /// The file has no content at all.
    #[error(
        "the file is empty: expected a header `trajectory,step,q0,...` and one row per sample"
    )]
    EmptyFile,
    /// The first line is not `trajectory,step,q0,...,q{n-1}`.
    #[error("line 1: bad header `{found}`: expected `{expected}`")]
    BadHeader {
        /// The header found.
        found: String,
        /// What a header for this data looks like.
        expected: String,
    },
    /// The header's joint count differs from the robot's.
    #[error("line 1: the header has {got} joint columns but the robot has {dof} joints; export all joints (q0..q{last})", last = dof.saturating_sub(1))]
    DofMismatch {
        /// Joint columns in the header.
        got: usize,
        /// Joints of the robot.
        dof: usize,
    },
    /// A row has a different number of fields than the header.
    #[error("line {line}: {got} fields, the header has {expected}; every row needs trajectory, step and all joints")]
    WrongColumnCount {
        /// Line (1-based).
        line: usize,
        /// Fields found.
        got: usize,
        /// Fields expected.
        expected: usize,
    },
    /// A field is not a number (or not a non-negative integer for trajectory/step).
    #[error("line {line}, column `{column}`: `{text}` is not {what}")]
    NotANumber {
        /// Line (1-based).
        line: usize,
        /// Column name.
        column: String,
        /// The field text.
        text: String,
        /// What was expected there.
        what: &'static str,
    },
    /// A joint value is NaN or infinite.
    #[error("line {line}, column `{column}`: {value} is not finite; joint values must be real numbers in radians")]
    NotFinite {
        /// Line (1-based).
        line: usize,
        /// Column name.
        column: String,
        /// The value.
        value: f64,
    },
    /// A joint value outside the URDF limits.
    #[error("line {line}: joint `{joint}` = {value} rad is outside its URDF limits [{lower}, {upper}]; wrap or clamp the angle")]
    OutsideLimits {
        /// Line (1-based).
        line: usize,
        /// Joint name.
        joint: String,
        /// The value (rad).
        value: f64,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
    /// A step is not the previous step + 1 (or a new trajectory does not start at 0).
    #[error("line {line}: trajectory {trajectory} has step {got} where step {expected} was due; steps run 0, 1, 2, ... in order")]
    StepOutOfOrder {
        /// Line (1-based).
        line: usize,
        /// Trajectory id.
        trajectory: u64,
        /// Step found.
        got: u64,
        /// Step expected.
        expected: u64,
    },
    /// A trajectory id reappears after another trajectory's rows.
    #[error("line {line}: trajectory {trajectory} continues after other trajectories (first block ended at line {first_end}); keep each trajectory's rows together")]
    NotContiguous {
        /// Line (1-based).
        line: usize,
        /// Trajectory id.
        trajectory: u64,
        /// Last line of its first block.
        first_end: usize,
    },
    /// A header but no samples.
    #[error("the file has a header but no samples; a data set needs at least one trajectory")]
    EmptyDataset,
}

fn header_for(dof: usize) -> String {
    let mut h = String::from("trajectory,step");
    for j in 0..dof {
        h.push_str(&format!(",q{j}"));
    }
    h
}

/// Reads a trajectory CSV; with a robot, the joint count and URDF limits are checked.
pub fn read_csv(path: &Path, robot: Option<&Robot>) -> Result<Dataset, CsvError> {
    let text = std::fs::read_to_string(path).map_err(|e| CsvError::Io {
        path: path.display().to_string(),
        message: format!("cannot read: {e}"),
    })?;
    parse_csv(&text, robot)
}

/// Parses trajectory CSV text (see the module docs for the format).
pub fn parse_csv(text: &str, robot: Option<&Robot>) -> Result<Dataset, CsvError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(CsvError::EmptyFile);
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let dof = cols.len().saturating_sub(2);
    let expected_header = header_for(dof.max(1));
    let good = dof >= 1
        && cols[0] == "trajectory"
        && cols[1] == "step"
        && cols[2..]
            .iter()
            .enumerate()
            .all(|(j, c)| *c == format!("q{j}"));
    if !good {
        return Err(CsvError::BadHeader {
            found: header.to_string(),
            expected: match robot {
                Some(r) => header_for(r.dof()),
                None => expected_header,
            },
        });
    }
    if let Some(r) = robot {
        if r.dof() != dof {
            return Err(CsvError::DofMismatch {
                got: dof,
                dof: r.dof(),
            });
        }
    }
    let mut data = Dataset::new(dof);
    let mut current: Vec<f64> = Vec::new();
    let mut cur_id: Option<u64> = None;
    let mut next_step = 0u64;
    let mut last_line = 1usize;
    // id -> last line of its block, for finished trajectories.
    let mut finished: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    let mut q = vec![0.0; dof];
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != dof + 2 {
            return Err(CsvError::WrongColumnCount {
                line,
                got: fields.len(),
                expected: dof + 2,
            });
        }
        let int = |k: usize| -> Result<u64, CsvError> {
            fields[k].parse::<u64>().map_err(|_| CsvError::NotANumber {
                line,
                column: cols[k].to_string(),
                text: fields[k].to_string(),
                what: "a non-negative integer",
            })
        };
        let id = int(0)?;
        let step = int(1)?;
        for j in 0..dof {
            let v: f64 = fields[j + 2].parse().map_err(|_| CsvError::NotANumber {
                line,
                column: cols[j + 2].to_string(),
                text: fields[j + 2].to_string(),
                what: "a number",
            })?;
            if !v.is_finite() {
                return Err(CsvError::NotFinite {
                    line,
                    column: cols[j + 2].to_string(),
                    value: v,
                });
            }
            if let Some(r) = robot {
                let l = r.limits()[j];
                if v < l.lower || v > l.upper {
                    return Err(CsvError::OutsideLimits {
                        line,
                        joint: r.joint_names()[j].clone(),
                        value: v,
                        lower: l.lower,
                        upper: l.upper,
                    });
                }
            }
            q[j] = v;
        }
        if cur_id != Some(id) {
            if let Some(&first_end) = finished.get(&id) {
                return Err(CsvError::NotContiguous {
                    line,
                    trajectory: id,
                    first_end,
                });
            }
            if let Some(prev) = cur_id {
                finished.insert(prev, last_line);
                data.push_trajectory(&current)
                    .expect("rows were validated: finite, whole, non-empty");
                current.clear();
            }
            cur_id = Some(id);
            next_step = 0;
        }
        if step != next_step {
            return Err(CsvError::StepOutOfOrder {
                line,
                trajectory: id,
                got: step,
                expected: next_step,
            });
        }
        next_step += 1;
        current.extend_from_slice(&q);
        last_line = line;
    }
    if cur_id.is_none() {
        return Err(CsvError::EmptyDataset);
    }
    data.push_trajectory(&current)
        .expect("rows were validated: finite, whole, non-empty");
    Ok(data)
}

/// Formats a data set as CSV text (trajectories numbered 0, 1, ... in order).
pub fn to_csv_string(data: &Dataset) -> String {
    let mut s = header_for(data.dof());
    s.push('\n');
    for t in 0..data.n_trajectories() {
        for (k, q) in data.trajectory_points(t).enumerate() {
            s.push_str(&format!("{t},{k}"));
            for v in q {
                s.push_str(&format!(",{v}"));
            }
            s.push('\n');
        }
    }
    s
}

/// Writes a data set as CSV: to a temporary file beside `path`, then renamed over
/// it, so readers never see a half-written file.
pub fn write_csv(path: &Path, data: &Dataset) -> Result<(), CsvError> {
    let io = |e: std::io::Error, what: &str| CsvError::Io {
        path: path.display().to_string(),
        message: format!("cannot {what}: {e}"),
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "data.csv".into());
    let tmp = dir.join(format!(".{file_name}.tmp.{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp).map_err(|e| io(e, "create temporary file"))?;
        f.write_all(to_csv_string(data).as_bytes())
            .map_err(|e| io(e, "write"))?;
        f.sync_all().map_err(|e| io(e, "sync"))?;
        std::fs::rename(&tmp, path).map_err(|e| io(e, "rename into place"))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> CsvError {
        parse_csv(text, Some(&Robot::ur3())).unwrap_err()
    }

    const H: &str = "trajectory,step,q0,q1,q2,q3,q4,q5\n";

    #[test]
    fn round_trip_is_lossless() {
        let d = Dataset::from_trajectories(
            6,
            &[
                vec![vec![0.1, -1.2, 1.3, 0.0, 1e-17, 3.0], vec![0.2; 6]],
                vec![vec![-0.3; 6]],
            ],
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d.csv");
        write_csv(&p, &d).unwrap();
        let back = read_csv(&p, Some(&Robot::ur3())).unwrap();
        assert_eq!(back, d);
        assert_eq!(back.digest(), d.digest());
    }

    #[test]
    fn each_bad_input_has_its_error() {
        assert_eq!(err(""), CsvError::EmptyFile);
        assert!(matches!(err("a,b,c\n"), CsvError::BadHeader { .. }));
        assert!(matches!(
            err("trajectory,step,q0,q1\n0,0,1,2\n"),
            CsvError::DofMismatch { got: 2, dof: 6 }
        ));
        assert_eq!(err(H), CsvError::EmptyDataset);
        assert!(matches!(
            err(&format!("{H}0,0,1,2,3\n")),
            CsvError::WrongColumnCount {
                line: 2,
                got: 5,
                ..
            }
        ));
        assert!(matches!(
            err(&format!("{H}0,0,1,2,x,0,0,0\n")),
            CsvError::NotANumber { line: 2, .. }
        ));
        assert!(matches!(
            err(&format!("{H}0,0,1,2,NaN,0,0,0\n")),
            CsvError::NotFinite { line: 2, .. }
        ));
        assert!(matches!(
            err(&format!("{H}0,0,1,2,inf,0,0,0\n")),
            CsvError::NotFinite { line: 2, .. }
        ));
        let e = err(&format!("{H}0,0,0,0,3.5,0,0,0\n"));
        assert!(
            matches!(&e, CsvError::OutsideLimits { line: 2, joint, .. } if joint == "elbow_joint")
        );
        assert!(matches!(
            err(&format!("{H}0,0,0,0,0,0,0,0\n0,2,0,0,0,0,0,0\n")),
            CsvError::StepOutOfOrder {
                line: 3,
                got: 2,
                expected: 1,
                ..
            }
        ));
        assert!(matches!(
            err(&format!(
                "{H}0,0,0,0,0,0,0,0\n1,0,0,0,0,0,0,0\n0,1,0,0,0,0,0,0\n"
            )),
            CsvError::NotContiguous {
                line: 4,
                trajectory: 0,
                first_end: 2
            }
        ));
        assert!(matches!(
            err(&format!("{H}0,-1,0,0,0,0,0,0\n")),
            CsvError::NotANumber { line: 2, .. }
        ));
    }

    #[test]
    fn without_robot_any_dof_and_no_limits() {
        let d = parse_csv("trajectory,step,q0,q1\n5,0,9,9\n5,1,9,9\n7,0,1,1\n", None).unwrap();
        assert_eq!((d.dof(), d.n_trajectories(), d.n_samples()), (2, 2, 3));
    }

    proptest::proptest! {
        #[test]
        fn random_text_never_panics(s in ".{0,300}") {
            let _ = parse_csv(&s, Some(&Robot::ur3()));
            let _ = parse_csv(&format!("{H}{s}"), Some(&Robot::ur3()));
            let _ = parse_csv(&s, None);
        }

        #[test]
        fn random_rows_never_panic(rows in proptest::collection::vec("[0-9,.eE+-]{0,40}", 0..10)) {
            let text = format!("{H}{}", rows.join("\n"));
            let _ = parse_csv(&text, Some(&Robot::ur3()));
        }
    }
}

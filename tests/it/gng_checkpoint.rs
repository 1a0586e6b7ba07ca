//! Checkpoint round trip, presets, and bad-input errors.

use crate::support;
use sonnplan::data::Dataset;
use sonnplan::sonn::checkpoint::{AnyModel, Checkpoint, CheckpointError};
use sonnplan::sonn::preset::{Preset, PresetError};
use sonnplan::sonn::trainer::{train, TrainError, TrainOptions};
use sonnplan::sonn::{Init, ModelKind};

#[test]
fn resume_is_bit_identical() {
    let data = support::synthetic(40, 30, 1); // N = 1200
    for file in ["gng-9.4.toml", "gng-9.4-neupy.toml", "gng-1.6.toml"] {
        let preset = Preset::load(&std::path::Path::new("configs/presets").join(file)).unwrap();
        let (straight, resumed) = support::straight_and_resumed(&data, &preset, 0, 1000, 2000);

        assert_eq!(resumed.model().steps(), 2000);
        let a = support::checkpoint(&data, straight).to_bytes().unwrap();
        let b = support::checkpoint(&data, resumed).to_bytes().unwrap();
        assert!(
            a == b,
            "{file}: resumed state differs from straight training"
        );
    }
}

#[test]
fn wrong_kind_version_and_garbage_are_errors() {
    let data = support::synthetic(5, 10, 2);
    let m = support::build_model(&data, &Preset::paper(ModelKind::Gng).unwrap(), 0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ckpt");
    support::checkpoint(&data, m).save(&path).unwrap();
    assert!(matches!(
        Checkpoint::load(&path, Some(ModelKind::Som)),
        Err(CheckpointError::WrongModel {
            expected: ModelKind::Som,
            found: ModelKind::Gng
        })
    ));
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[8] = bytes[8].wrapping_add(1);
    std::fs::write(&path, &bytes).unwrap();
    let e = Checkpoint::load(&path, None).unwrap_err();
    assert!(matches!(e, CheckpointError::Version { .. }), "{e}");
    std::fs::write(&path, b"trajectory,step,q0\n").unwrap();
    assert!(matches!(
        Checkpoint::load(&path, None),
        Err(CheckpointError::NotACheckpoint { .. })
    ));
    bytes[8] = bytes[8].wrapping_sub(1);
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&path, &bytes).unwrap();
    assert!(matches!(
        Checkpoint::load(&path, None),
        Err(CheckpointError::Corrupt { .. })
    ));
}

#[test]
fn other_joint_count_and_empty_data_are_errors() {
    let data = support::synthetic(5, 10, 2);
    let preset = Preset::paper(ModelKind::Gng).unwrap();
    let mut m = support::build_model(&data, &preset, 0);
    let three = Dataset::from_trajectories(3, &[vec![vec![0.0, 0.0, 0.0]; 4]]).unwrap();
    assert_eq!(
        train(m.model_mut(), &three, 1, &TrainOptions::default()).unwrap_err(),
        TrainError::Dof {
            expected: 6,
            found: 3
        }
    );
    let c = support::checkpoint(&data, m);
    assert!(matches!(
        c.check_data(&three),
        Err(CheckpointError::Dof { .. })
    ));
    let empty = Dataset::new(6);
    let init = Init {
        data: &empty,
        total_steps: 0,
        seed: 1,
    };
    let e = AnyModel::build(ModelKind::Gng, &preset.params, &init).unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
}

#[test]
fn presets_reject_unknown_keys_and_ranges() {
    let base = include_str!("../../configs/presets/gng-9.4.toml");
    let unknown = base.replace("lambda = 20", "lamda = 20");
    let e = Preset::parse(&unknown, "x").unwrap_err();
    assert!(
        matches!(e, PresetError::Params { .. }) && e.to_string().contains("lamda"),
        "{e}"
    );
    let range = base.replace("delta = 0.3", "delta = 3.0");
    let e = Preset::parse(&range, "x").unwrap_err().to_string();
    assert!(e.contains("delta"), "{e}");
    let train_key = base.replace("runs = 4", "runs = 4\nepochs = 2");
    let e = Preset::parse(&train_key, "x").unwrap_err().to_string();
    assert!(e.contains("epochs"), "{e}");
    // Every shipped preset parses.
    for f in std::fs::read_dir("configs/presets").unwrap() {
        let p = f.unwrap().path();
        Preset::load(&p).unwrap_or_else(|e| panic!("{e}"));
    }
    let paper = Preset::paper(ModelKind::Gng).unwrap();
    assert_eq!(paper.train.runs, 4);
}

//! Checkpoint round trip, presets, and bad-input errors.

mod common;

use sonnplan::data::Dataset;
use sonnplan::sonn::checkpoint::{AnyModel, Checkpoint, CheckpointError};
use sonnplan::sonn::preset::{Preset, PresetError};
use sonnplan::sonn::trainer::{train, TrainConfig, TrainError, TrainOptions};
use sonnplan::sonn::{Init, ModelKind};

fn fresh(data: &Dataset, preset: &Preset) -> AnyModel {
    let init = Init {
        data,
        total_steps: 0,
        seed: preset.train.seed,
    };
    AnyModel::build(preset.model.kind, &preset.params, &init).unwrap()
}

fn ckpt(data: &Dataset, model: AnyModel) -> Checkpoint {
    Checkpoint {
        kind: model.kind(),
        data_digest: data.digest(),
        dof: data.dof(),
        train: TrainConfig::default(),
        model,
    }
}

#[test]
fn resume_is_bit_identical() {
    let data = common::synthetic(40, 30, 1); // N = 1200
    for file in ["gng-9.4.toml", "gng-9.4-neupy.toml", "gng-1.6.toml"] {
        let preset = Preset::load(&std::path::Path::new("configs/presets").join(file)).unwrap();
        let mut straight = fresh(&data, &preset);
        let opts = |s| TrainOptions {
            stop_at: Some(s),
            progress: false,
        };
        train(straight.model_mut(), &data, 2, &opts(2000)).unwrap();

        let mut half = fresh(&data, &preset);
        train(half.model_mut(), &data, 2, &opts(1000)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.ckpt");
        ckpt(&data, half).save(&path).unwrap();
        let mut resumed = Checkpoint::load(&path, Some(ModelKind::Gng)).unwrap().model;
        train(resumed.model_mut(), &data, 2, &opts(2000)).unwrap();

        assert_eq!(resumed.model().steps(), 2000);
        let a = ckpt(&data, straight).to_bytes().unwrap();
        let b = ckpt(&data, resumed).to_bytes().unwrap();
        assert!(
            a == b,
            "{file}: resumed state differs from straight training"
        );
    }
}

#[test]
fn wrong_kind_version_and_garbage_are_errors() {
    let data = common::synthetic(5, 10, 2);
    let m = fresh(&data, &Preset::paper(ModelKind::Gng).unwrap());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ckpt");
    ckpt(&data, m).save(&path).unwrap();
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
    let data = common::synthetic(5, 10, 2);
    let preset = Preset::paper(ModelKind::Gng).unwrap();
    let mut m = fresh(&data, &preset);
    let three = Dataset::from_trajectories(3, &[vec![vec![0.0, 0.0, 0.0]; 4]]).unwrap();
    assert_eq!(
        train(m.model_mut(), &three, 1, &TrainOptions::default()).unwrap_err(),
        TrainError::Dof {
            expected: 6,
            found: 3
        }
    );
    let c = ckpt(&data, m);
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
    let base = include_str!("../configs/presets/gng-9.4.toml");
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

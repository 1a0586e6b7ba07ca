//! Writes the default (paper-scale) generated data set to `$SONN_DATA_OUT` for the
//! faithfulness study in docs/gng.md (until `sonnplan generate` is wired up).
//! Run: `SONN_DATA_OUT=/tmp/default.csv cargo test --release --test gng_faithfulness_data -- --ignored`

#[test]
#[ignore = "writes a file; run on demand"]
fn write_default_data_set() {
    let Ok(out) = std::env::var("SONN_DATA_OUT") else {
        return;
    };
    let robot = sonnplan::robot::Robot::ur3();
    let scene = sonnplan::scene::Scene::table_and_barrier();
    let (data, _report) = sonnplan::data::generate::generate(
        &sonnplan::data::generate::GenerateConfig::default(),
        &robot,
        &scene,
    )
    .unwrap();
    sonnplan::data::write_csv(std::path::Path::new(&out), &data).unwrap();
    eprintln!(
        "{} trajectories, {} samples → {out}",
        data.n_trajectories(),
        data.n_samples()
    );
}

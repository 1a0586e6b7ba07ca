//! One file per subcommand, and what several of them share.

pub mod bench;
pub mod check;
pub mod demo;
pub mod eval;
pub mod export;
pub mod fk;
pub mod generate;
pub mod inspect;
pub mod plan;
pub mod plot;
pub mod plot_arm;
pub mod plot_network;
pub mod publish;
pub mod retrain;
pub mod serve;
pub mod status;
pub mod study;
pub mod study_merge;
pub mod train;
pub mod verify;

/// The robot (`--urdf`, tip `tool0`; default the UR3) and the scene (`--scene`; default
/// the table with the barrier) a command works in.
pub fn robot_and_scene(
    urdf: Option<&std::path::Path>,
    scene: Option<&std::path::Path>,
) -> anyhow::Result<(sonnplan::robot::Robot, sonnplan::scene::Scene)> {
    let robot = match urdf {
        Some(p) => sonnplan::robot::Robot::from_urdf_file(p, "tool0")?,
        None => sonnplan::robot::Robot::ur3(),
    };
    let scene = match scene {
        Some(p) => sonnplan::scene::Scene::from_toml_file(p)?,
        None => sonnplan::scene::Scene::table_and_barrier(),
    };
    Ok((robot, scene))
}

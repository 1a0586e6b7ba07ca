//! One file per subcommand.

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
pub mod plot_network;
pub mod publish;
pub mod retrain;
pub mod serve;
pub mod status;
pub mod study;
pub mod train;
pub mod verify;

//! The integration tests, one binary: a module per capability and one
//! support module, so the suite links once instead of once per file.
//! (The allocation-counting tests are `tests/no_alloc.rs`: its global
//! counting allocator must not count these tests.)

mod support;

mod checks_simd;
mod cli_output;
mod docs_commands;
mod foundation_cli;
mod foundation_generate;
mod foundation_robot;
mod foundation_scene;
mod gng_checkpoint;
mod gng_cli;
mod gng_steps;
mod graph_file_defects;
mod graph_file_fuzz;
mod graph_file_integration;
mod graph_file_publish;
mod graph_file_roundtrip;
mod house;
mod ipc_capi;
mod ipc_python;
mod metrics_by_hand;
mod models_grow;
mod models_grow_cli;
mod models_grow_framework;
mod models_grow_sgng;
mod models_som;
mod models_som_checkpoint;
mod models_som_gas;
mod oracle_gng;
mod oracle_graph;
mod oracle_som;
mod plan_bridge;
mod plan_reduction_wavefront;
mod plan_search_exact;
mod planner_obstacles;
mod planner_safety;
mod planner_scene_edges;
mod service_bench;
mod service_faults;
mod service_obstacles;
mod service_realtime;
mod service_sonn;
mod service_statuses;
mod service_tools;
mod sonn_bit_identical;
mod study;
mod study_docs;
mod study_shard;
mod swap_basic;
mod swap_bench;
mod swap_faults;
mod swap_load;
mod swap_mirrors;
mod swap_retrain;
mod swap_security;
mod swap_soak;
mod swap_truth;
mod traj_smooth_timing;

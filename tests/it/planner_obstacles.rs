//! Request obstacles on the roadmap: the stored workspace-to-roadmap map is
//! conservative against the exact check, a damaged map is refused on open
//! with its reason, and boxes that cut the roadmap are bridged (or refused)
//! within the deadline, every served path free in the independent re-check.

use std::time::Instant;

use crate::support::recheck::clearance;
use crate::support::{q32, rows, scene_planner, tool_tip, trajectory_graph};
use sonnplan::client::bench::barrier_region;
use sonnplan::graph::file::format::{reseal, Header, SectionEntry, HEADER_LEN, SECTION_ENTRY_LEN};
use sonnplan::graph::file::{GraphFile, MapInfo, OpenError, SectionKind};
use sonnplan::plan::check::SceneCheck;
use sonnplan::plan::{Exclusion, MotionCheck};
use sonnplan::robot::Robot;
use sonnplan::scene::obstacle_spec::random_boxes;
use sonnplan::scene::Scene;
use sonnplan_ipc::{Obstacle, PlanRequest, PlanResponse, Status, DONE_BRIDGED_CUT};

#[test]
fn the_map_lists_every_edge_the_exact_check_finds_blocked() {
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let (g, _) = trajectory_graph(&robot, &scene, 12);
    let (img, _) = scene_planner(&robot, &scene, &g, 0.6);
    let file = GraphFile::from_bytes(&img, Default::default()).unwrap();
    let map = file.workspace_map().expect("the export writes the map");
    let mut check = SceneCheck::new(robot.clone(), scene.clone());
    let mut always = Exclusion::new(file.n_edges(), 0);
    check.attach(&file, &mut always).unwrap();
    let (lo, hi) = barrier_region(&scene);
    let (mut blocked, mut listed) = (0usize, 0usize);
    for k in 0..40u64 {
        let boxes = random_boxes(1 + (k % 4) as usize, 100 + k, lo, hi);
        let req = PlanRequest::new(k, &[0.0; 6], &[0.0; 6], 1000).with_obstacles(&boxes);
        check.begin(&req).unwrap();
        let mut near = vec![false; file.n_edges()];
        let mut i = 0;
        while let Some((a, c)) = check.obstacle_aabb(i) {
            map.edges_near(a, c, |e| near[e as usize] = true);
            i += 1;
        }
        assert_eq!(i, boxes.len());
        listed += near.iter().filter(|&&x| x).count();
        for e in 0..file.n_edges() as u32 {
            if always.contains(e) || check.edge_free(&file, e) {
                continue;
            }
            blocked += 1;
            assert!(
                near[e as usize],
                "request {k}: edge {e} is blocked but not in the map's cells"
            );
            assert!(check.edge_may_be_blocked(&file, e), "request {k}: edge {e}");
        }
    }
    assert!(blocked > 20, "the boxes blocked only {blocked} edges");
    assert!(listed >= blocked);
}

/// The image's section table entry of `kind`.
fn entry(img: &[u8], kind: SectionKind) -> SectionEntry {
    let h: Header = bytemuck::pod_read_unaligned(&img[..HEADER_LEN]);
    (0..h.section_count as usize)
        .map(|i| {
            let o = HEADER_LEN + i * SECTION_ENTRY_LEN;
            bytemuck::pod_read_unaligned::<SectionEntry>(&img[o..o + SECTION_ENTRY_LEN])
        })
        .find(|e| e.kind == kind.code())
        .expect("section present")
}

#[test]
fn a_damaged_or_inconsistent_map_is_refused_with_its_reason() {
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let (g, _) = trajectory_graph(&robot, &scene, 4);
    let (img, _) = scene_planner(&robot, &scene, &g, 0.6);
    let edges = entry(&img, SectionKind::MapCellEdges);
    let info = entry(&img, SectionKind::MapInfo);
    let refused = |edit: &dyn Fn(&mut Vec<u8>)| {
        let mut bad = img.clone();
        edit(&mut bad);
        reseal(&mut bad);
        match GraphFile::from_bytes(&bad, Default::default()) {
            Err(OpenError::Map { reason }) => reason,
            Err(e) => panic!("refused for another reason: {e}"),
            Ok(_) => panic!("a damaged map was accepted"),
        }
    };
    let at = edges.offset as usize;
    let reason = refused(&|b| b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes()));
    assert!(reason.contains("out of range"), "{reason}");
    // Another cell size: the lists no longer hold the edges their cells meet.
    let reason = refused(&|b| {
        let o = info.offset as usize;
        let mut m: MapInfo = bytemuck::pod_read_unaligned(&b[o..o + 64]);
        m.cell_m *= 0.5;
        b[o..o + 64].copy_from_slice(bytemuck::bytes_of(&m));
    });
    assert!(reason.contains("missing"), "{reason}");
    // Every list emptied (offsets all zero but the entry count kept).
    let offs = entry(&img, SectionKind::MapCellOffsets);
    let reason = refused(&|b| {
        let (o, n) = (offs.offset as usize, offs.len as usize);
        b[o..o + n].iter_mut().for_each(|x| *x = 0);
    });
    assert!(reason.contains("rise from 0"), "{reason}");
    // One section gone: the kind code of the offsets made unknown.
    let reason = refused(&|b| {
        let h: Header = bytemuck::pod_read_unaligned(&b[..HEADER_LEN]);
        for i in 0..h.section_count as usize {
            let o = HEADER_LEN + i * SECTION_ENTRY_LEN;
            if b[o..o + 4] == SectionKind::MapCellOffsets.code().to_le_bytes() {
                b[o..o + 4].copy_from_slice(&9999u32.to_le_bytes());
            }
        }
    });
    assert!(reason.contains("only some"), "{reason}");
}

/// A wall of boxes around the tool at the middle of a trajectory's path: on
/// a graph of a few trajectories it cuts the roadmap; the bridge finds a way
/// over or around, or the request is refused `IN_COLLISION` within its
/// deadline. Every served path is free for the whole arm (independent
/// re-check: its own kinematics and distances, 1 mrad steps).
#[test]
fn a_wall_that_cuts_the_roadmap_is_bridged_or_refused_within_the_deadline() {
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let (g, trajectories) = trajectory_graph(&robot, &scene, 8);
    let (_, mut p) = scene_planner(&robot, &scene, &g, 0.6);
    let mut out = Box::<PlanResponse>::default();
    let (mut bridged, mut refused, mut tried) = (0, 0, 0);
    for (k, r) in trajectories.iter().enumerate() {
        let (a, b) = (g.weight(r.start), g.weight(r.end - 1));
        let req = PlanRequest::new(k as u64, &q32(a), &q32(b), 50_000);
        p.plan(&req, Instant::now(), &mut out);
        if out.status() != Status::Ok || out.n_waypoints < 7 {
            continue;
        }
        let path = rows(&out);
        let c = tool_tip(&robot, &path[path.len() / 2]);
        // A 3 × 3 wall of 4 cm boxes across the tool's way at the middle.
        let wall: Vec<Obstacle> = (0..8)
            .map(|i| {
                let (dx, dz) = ((i % 3) as f32 - 1.0, (i / 3) as f32 - 1.0);
                Obstacle::new_box(
                    [c[0] + 0.04 * dx, c[1], c[2] + 0.04 * dz],
                    [0.02; 3],
                    [0.0; 4],
                )
            })
            .collect();
        let req = req.with_obstacles(&wall);
        let t = Instant::now();
        *out = PlanResponse::default();
        p.plan(&req, t, &mut out);
        let took = t.elapsed();
        assert!(
            took.as_micros() < 50_000 + 20_000,
            "request {k} took {took:?}"
        );
        match out.status() {
            Status::Ok => {
                let q = rows(&out);
                let c = clearance(&wall, Some(&scene), &q);
                assert!(c.distance > 0.0, "request {k}: {c:?}");
                if out.done_flags & DONE_BRIDGED_CUT != 0 {
                    assert!(out.bridge_nodes > 0 && out.edges_checked > 0);
                    bridged += 1;
                }
                tried += 1;
            }
            Status::InCollision | Status::DeadlineExceeded => {
                assert_eq!(out.n_waypoints, 0);
                refused += 1;
                tried += 1;
            }
            st => panic!("request {k}: {st:?} detail {}", out.detail),
        }
    }
    assert!(
        tried >= 4 && bridged >= 1,
        "tried {tried}, bridged {bridged}, refused {refused}"
    );
}

/// The `docs/service.md` benchmark commands (*Obstacles*, measured), as
/// written but on a graph of 12 generated trajectories and 40 requests: both
/// obstacle cases are reported with the reference RRT-Connect's share.
#[test]
fn the_documented_obstacle_benchmarks_run_and_report_the_reference() {
    use sonnplan::data::generate::{generate, GenerateConfig};
    use sonnplan::graph::file::GraphMeta;
    use sonnplan::plan::export::{write_graph, WriteOptions};
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let dir = tempfile::tempdir().unwrap();
    let cfg = GenerateConfig {
        trajectories: Some(12),
        ..GenerateConfig::default()
    };
    let (data, _) = generate(&cfg, &robot, &scene).unwrap();
    let csv = dir.path().join("data.csv");
    sonnplan::data::write_csv(&csv, &data).unwrap();
    let (g, _) = trajectory_graph(&robot, &scene, 12);
    let sonn = dir.path().join("graph.sonn");
    write_graph(
        &sonn,
        &g,
        &GraphMeta::default(),
        &robot,
        &WriteOptions::default(),
    )
    .unwrap();
    let (graph, csv) = (sonn.to_str().unwrap(), csv.to_str().unwrap());
    for case in [&["on-path"][..], &["random", "8"][..]] {
        let mut args = vec!["bench", "--in-process", "--graph", graph, "--data", csv];
        args.extend(["--requests", "40", "--deadline-us", "50000", "--obstacles"]);
        args.extend_from_slice(case);
        args.extend(["--rrt-reference", "--json"]);
        let (ok, out, err) = crate::support::output(&args);
        assert!(ok, "{case:?}: {out}{err}");
        let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        // 12 trajectories give 11 pairs; the reference plans each once more.
        let r = &j["reference"];
        let (pairs, ok, solved) = (
            r["pairs"].as_u64().unwrap(),
            r["answered_ok"].as_u64().unwrap(),
            r["solved_by_reference"].as_u64().unwrap(),
        );
        assert!(
            pairs == 11 && ok >= 1 && ok + solved <= pairs,
            "{case:?}: {j}"
        );
        assert!(
            j["statuses"]["OK"].as_u64().unwrap_or(0) >= 1,
            "{case:?}: {j}"
        );
        assert!(
            j["edges_checked"]["max"].as_u64().is_some(),
            "{case:?}: {j}"
        );
    }
}

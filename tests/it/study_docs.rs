//! The commands docs/study.md shows, run as written in a scratch directory — with
//! `--quick` appended, so that the study (15 minutes at the paper's scale) runs at 40
//! trajectories per data set: the seeds, the intervals and the four-way verdicts are
//! what it checks, not the paper's numbers.

use crate::docs_commands::sh_lines;
use crate::support::process::sonnplan;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[test]
fn study_page_commands_run_and_give_seeded_verdicts() {
    let page = std::fs::read_to_string(format!("{ROOT}/docs/study.md")).unwrap();
    let lines = sh_lines(&page, "# The paper's study");
    let dir = tempfile::tempdir().unwrap();
    let mut ran = 0;
    for line in &lines {
        let line = line.split("  #").next().unwrap().trim();
        if line == "cargo build --release" {
            continue; // the binary under test is built
        }
        let args = line
            .strip_prefix("./target/release/sonnplan ")
            .unwrap_or_else(|| panic!("docs/study.md shows an unknown command: {line}"));
        let mut argv: Vec<&str> = args.split_whitespace().collect();
        argv.push("--quick");
        let o = sonnplan()
            .args(&argv)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{line}: {err}");
        ran += 1;
    }
    assert_eq!(ran, 1, "one study command: {lines:?}");
    let rep: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/study/study.json")).unwrap(),
    )
    .unwrap();
    let (seeds, data_seeds) = (
        rep["seeds"].as_u64().unwrap(),
        rep["data_seeds"].as_array().unwrap().len() as u64,
    );
    assert!(seeds >= 2 && data_seeds >= 2, "{seeds} x {data_seeds}");
    let rows = rep["rows"].as_array().unwrap();
    let count = |table: &str, id: &str| {
        rows.iter()
            .filter(|r| r["data"] == "paper" && r["table"] == table && r["id"] == id)
            .count() as u64
    };
    // Verdict rows once per replicate, the others once.
    assert_eq!(count("gng-params", "9.3"), seeds * data_seeds);
    assert_eq!(count("models", "gamma-som"), seeds * data_seeds);
    assert_eq!(count("gng-params", "1.1"), 1);
    // Different seeds train different networks.
    let qes: Vec<f64> = rows
        .iter()
        .filter(|r| r["data"] == "paper" && r["id"] == "9.4")
        .map(|r| r["evaluation"]["qe"].as_f64().unwrap())
        .collect();
    assert!(qes.windows(2).any(|w| w[0] != w[1]), "{qes:?}");
    let md = std::fs::read_to_string(dir.path().join("docs/study.md")).unwrap();
    let summary = &md[md.find("### The four verdicts").expect("summary table")..];
    let outcomes = [
        "holds",
        "does not hold",
        "premise not met",
        "inconclusive (margin within noise)",
    ];
    for h in ["H1", "H2", "H3", "H4"] {
        let row = summary
            .lines()
            .find(|l| l.starts_with(&format!("| {h} ")))
            .unwrap_or_else(|| panic!("no {h} row:\n{summary}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        // | H | the paper | all | paper | planner |
        for c in &cells[3..cells.len() - 1] {
            assert!(outcomes.contains(c), "{h}: {c:?} in {row}");
        }
    }
    assert!(md.contains(" ± "), "intervals in the cells");
    assert!(md.contains("mean ± 95 % CI"), "{md}");
}

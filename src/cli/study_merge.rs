//! `sonnplan study merge DIR...`: the tables, verdicts, `study.md` and pictures of a
//! study run as shards (`study --shard i/n`), as one run would write them.

use std::path::PathBuf;

use anyhow::Context;

use sonnplan::study::{self, shard, ShardFile};

/// The subcommands of `sonnplan study`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Merge the shards of one study (`study --shard i/n`, every i once) into its report.
    Merge(MergeArgs),
}

/// Arguments of `sonnplan study merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shards' output directories (each holds shard.cbor), every shard once.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory (study.json, study.md, study.png, the qualitative pictures).
    #[arg(long, default_value = "out/study")]
    pub out: PathBuf,
    /// Also write the report as DIR/study.md with its pictures (e.g. `--docs docs`).
    #[arg(long)]
    pub docs: Option<PathBuf>,
    /// Print study.json (compact) on stdout instead of the Markdown tables.
    #[arg(long)]
    pub json: bool,
}

/// Runs `sonnplan study merge`.
pub fn run(a: MergeArgs) -> anyhow::Result<()> {
    let mut shards = Vec::new();
    for d in &a.dirs {
        shards.push((d.clone(), ShardFile::read(d)?));
    }
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let merged = shard::merge(shards, &command)?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating the output directory {}", a.out.display()))?;
    for p in &merged.pictures {
        let to = a
            .out
            .join(p.file_name().context("a picture has a file name")?);
        if *p != to {
            std::fs::copy(p, &to)
                .with_context(|| format!("copying {} to {}", p.display(), to.display()))?;
        }
    }
    let report = &merged.report;
    study::write_outputs(report, &a.out)?;
    if let Some(docs) = &a.docs {
        study::write_docs(report, &a.out, docs)?;
        eprintln!("wrote {}/study.md and its pictures", docs.display());
    }
    if a.json {
        println!("{}", serde_json::to_string(report)?);
    } else {
        println!("{}", study::markdown(report, "study.png"));
    }
    eprintln!(
        "merged {} shards ({} rows) into {}/study.json, study.md, study.png",
        report.shards.len(),
        report.rows.len(),
        a.out.display()
    );
    Ok(())
}

//! Writing a study's JSON, Markdown and pictures.

use std::path::Path;

use super::run::StudyReport;
use super::{markdown, plot_study};
use super::{write_json, write_text, StudyError};

/// Writes `study.json`, `study.md` and `study.png` into `dir`.
pub fn write_outputs(report: &StudyReport, dir: &Path) -> Result<(), StudyError> {
    write_json(&dir.join("study.json"), report)?;
    write_text(&dir.join("study.md"), &markdown(report, "study.png"))?;
    plot_study(report, &dir.join("study.png"))?;
    Ok(())
}

/// Copies the report and its pictures from `out` into `docs` (`docs/study.md`,
/// `docs/study.png`, `docs/qualitative-*.png`), so that one command regenerates the page.
pub fn write_docs(report: &StudyReport, out: &Path, docs: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(docs).map_err(|source| StudyError::Io {
        path: docs.display().to_string(),
        source,
    })?;
    write_text(&docs.join("study.md"), &markdown(report, "study.png"))?;
    let mut pics = vec!["study.png".to_string()];
    for q in &report.qualitative {
        pics.push(q.h1_png.clone());
        pics.push(q.models_png.clone());
    }
    for p in pics {
        std::fs::copy(out.join(&p), docs.join(&p)).map_err(|source| StudyError::Io {
            path: docs.join(&p).display().to_string(),
            source,
        })?;
    }
    Ok(())
}

//! Progress bars for long work (generation, training, studies).
//!
//! One place so that every command looks the same and so that tests and CI
//! (no terminal) stay quiet: indicatif hides bars when stderr is not a TTY.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `len` units of work, labelled `what`.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix:>10} [{elapsed_precise}] {wide_bar} {pos}/{len} ({eta}) {msg}",
        )
        .expect("static template is valid")
        .progress_chars("=> "),
    );
    pb.set_prefix(what.to_string());
    pb
}

//! Writes sample reports (2-D, 3-D, refuted, 300 agents) into a directory,
//! for the browser check and the README screenshot:
//!
//! ```text
//! cargo run --release --example report_sample -- OUT_DIR
//! ```
//!
//! For each sample it writes `NAME.cert.json` (the hand-made, unsigned
//! sample certificate), `NAME.html`, and `NAME.md` with its SVG figures, and
//! prints the sizes and rendering times.

use std::path::PathBuf;
use std::time::Instant;

#[path = "../tests/support/sample.rs"]
mod sample;
use sample::{certificate, Sample};
use tubecert::report::{render_html, render_markdown, MarkdownOptions, Verification};

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "report-samples".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let samples = [
        ("sample-2d", Sample::Certified2d),
        ("sample-3d", Sample::Certified3d),
        ("sample-refuted", Sample::Refuted2d),
        ("sample-300-agents", Sample::Large(300)),
    ];
    for (name, s) in samples {
        let cert = certificate(s);
        std::fs::write(
            dir.join(format!("{name}.cert.json")),
            serde_json::to_string_pretty(&cert)?,
        )?;
        let t = Instant::now();
        // The samples are unsigned: shown as not verified.
        let unsigned = Verification::not_verified("a sample certificate, not signed");
        let html = render_html(&cert.to_string(), &unsigned)?;
        let html_time = t.elapsed();
        std::fs::write(dir.join(format!("{name}.html")), &html)?;
        let t = Instant::now();
        let md = render_markdown(
            &cert.to_string(),
            &unsigned,
            &MarkdownOptions {
                figure_stem: name.to_string(),
                html_link: None,
                figure_base_url: None,
            },
        )?;
        let md_time = t.elapsed();
        std::fs::write(dir.join(format!("{name}.md")), &md.text)?;
        for f in &md.figures {
            std::fs::write(dir.join(&f.file_name), &f.svg)?;
        }
        println!(
            "{name}: html {} bytes in {:.1} ms, md {} bytes + {} figures in {:.1} ms",
            html.len(),
            html_time.as_secs_f64() * 1e3,
            md.text.len(),
            md.figures.len(),
            md_time.as_secs_f64() * 1e3
        );
    }
    println!("wrote {}", dir.display());
    Ok(())
}

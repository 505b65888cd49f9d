//! `view.html`: a self-contained playback page of a run (and of its
//! compared run), built from the files the run wrote.
//!
//! The page is one HTML file: its style and script are compiled into mauv
//! (`view.css`, `view.js`, included here), the run's data is embedded as
//! JSON ([`data`]); it loads nothing from the network and needs no build
//! step. `mauv run` writes it before `summary.json`; `mauv view DIR`
//! writes it again for an existing run directory.
//!
//! The script keeps what it last drew in `window.mauvDrawn` (per panel:
//! the time, every frame ring with its centre and radius, every vehicle's
//! drawn position and heading, the ghost estimates and the outcome marks),
//! which the browser tests compare with `trace.tr` and `timeseries.csv`.

pub mod data;
pub mod scene;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::output::dir::{check_own_file, DirKind, OutDir, Reuse};
use crate::output::{atomic_write, temp_path};
use crate::Error;

use data::MAX_TRACE_LINES;
use scene::SCENE_FILE;
pub use scene::{Scene, SceneNode, SceneTeam};

/// File name of the page in a run directory.
pub const VIEW_FILE: &str = "view.html";

/// Subdirectory of a run that holds its compared run.
pub const COMPARE_DIR: &str = "compare";

const PAGE: &str = include_str!("page.html");
const STYLE: &str = include_str!("view.css");
const SCRIPT: &str = include_str!("view.js");

/// Everything the page embeds.
#[derive(Serialize)]
struct ViewData {
    /// `mauv <version>`.
    generator: String,
    /// This run first, then its compared run if there is one.
    runs: Vec<data::ViewRun>,
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Does `dir` hold a compared run of the same `mauv run`?
fn has_compared(dir: &Path) -> bool {
    let c = dir.join(COMPARE_DIR);
    c.join(SCENE_FILE).exists() && c.join("summary.json").exists()
}

/// The page for the run in `dir` (and `dir/compare/` if present).
/// `summary_json` stands in for `dir/summary.json` (a run writes its view
/// before its summary).
pub fn build_html(dir: &Path, summary_json: Option<&str>) -> Result<String, Error> {
    let mut runs = vec![data::read_run(dir, ".", summary_json, MAX_TRACE_LINES)?];
    if has_compared(dir) {
        runs.push(data::read_run(&dir.join(COMPARE_DIR), COMPARE_DIR, None, MAX_TRACE_LINES)?);
    }
    let title = format!("{} — mauv view", runs[0].scene.scenario);
    let d = ViewData { generator: format!("mauv {}", env!("CARGO_PKG_VERSION")), runs };
    // Inside a <script> element nothing may read as a closing tag; `<`
    // only occurs inside JSON strings, where `\u003c` means the same.
    let json = serde_json::to_string(&d).expect("view data serializes").replace('<', "\\u003c");
    let mut out = String::with_capacity(PAGE.len() + STYLE.len() + SCRIPT.len() + json.len());
    let mut rest = PAGE;
    for (marker, value) in [
        ("@TITLE@", html_escape(&title)),
        ("@STYLE@", STYLE.to_string()),
        ("@DATA@", json),
        ("@SCRIPT@", SCRIPT.to_string()),
    ] {
        let (a, b) = rest.split_once(marker).expect("page template has its markers in order");
        out.push_str(a);
        out.push_str(&value);
        rest = b;
    }
    out.push_str(rest);
    Ok(out)
}

/// The first bytes of every page mauv writes: `mauv view --out FILE`
/// replaces only a file that starts with them (see
/// [`crate::output::dir::check_own_file`]).
const VIEW_MARKER: &str = "<!doctype html>\n<!-- mauv view:";

/// Write `dir/view.html` (recorded in the run directory's ledger, so the
/// rules of [`OutDir`] hold) or the page `to`, which must be new or a page
/// mauv wrote; returns its path.
pub fn write(dir: &Path, summary_json: Option<&str>, to: Option<&Path>) -> Result<PathBuf, Error> {
    let html = build_html(dir, summary_json)?;
    match to {
        None => {
            let out = OutDir::open(dir, DirKind::Run, Reuse::Keep)?;
            out.write(VIEW_FILE, html.as_bytes())?;
            Ok(dir.join(VIEW_FILE))
        }
        Some(path) => {
            check_own_file(path, VIEW_MARKER.as_bytes(), "a mauv view page")?;
            check_own_file(&temp_path(path), VIEW_MARKER.as_bytes(), "a mauv view page")?;
            atomic_write(path, html.as_bytes())?;
            Ok(path.to_path_buf())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn template_markers_are_in_order_and_assets_have_none() {
        assert!(PAGE.starts_with(VIEW_MARKER), "the page starts with the marker mauv view --out checks");
        let mut rest = PAGE;
        for m in ["@TITLE@", "@STYLE@", "@DATA@", "@SCRIPT@"] {
            let (_, b) = rest.split_once(m).unwrap_or_else(|| panic!("marker {m} missing or out of order"));
            rest = b;
            assert!(!STYLE.contains(m) && !SCRIPT.contains(m), "{m} inside an asset");
        }
        // Self-contained: nothing is fetched.
        for asset in [PAGE, STYLE, SCRIPT] {
            for needle in ["http://", "https://", "src=\"", "@import", "fetch(", "XMLHttpRequest"] {
                assert!(!asset.contains(needle), "asset refers out: {needle}");
            }
        }
    }
}

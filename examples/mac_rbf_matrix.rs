//! Average a finished sweep (by default `out/mac_rbf_matrix`) over its
//! seeds: writes `matrix.csv` and `matrix_<column>.svg` next to its
//! `results.csv`, and prints the table.
//!
//! ```text
//! mauv sweep experiments/mac_rbf_matrix.ron
//! cargo run --release --example mac_rbf_matrix -- out/mac_rbf_matrix
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/mac_rbf_matrix".to_string()));
    let name = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let result = mauv::output::matrix::average(&dir).and_then(|t| {
        use mauv::output::dir::{DirKind, OutDir, Reuse};
        mauv::output::matrix::write(&OutDir::open(&dir, DirKind::Sweep, Reuse::Keep)?, &name, &t)?;
        Ok(t)
    });
    match result {
        Ok(t) => {
            println!("{},runs,{}", t.axes.join(","), t.columns.join(","));
            for row in &t.rows {
                let v: Vec<String> = row.means.iter().map(|x| format!("{x:.4}")).collect();
                println!("{},{},{}", row.key.join(","), row.runs, v.join(","));
            }
            println!("wrote {}", dir.join("matrix.csv").display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

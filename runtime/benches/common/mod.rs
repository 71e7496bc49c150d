//! Prints the medians criterion measured (criterion itself prints means with their interval).

use std::path::PathBuf;

/// Criterion's output directory: `$CRITERION_HOME`, else `<target>/criterion` next to this bench
/// binary (`<target>/release/deps/<bench>`).
fn criterion_dir() -> Option<PathBuf> {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return Some(PathBuf::from(home));
    }
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.parent()?.parent()?.join("criterion"))
}

/// The median (ns) criterion stored for `group/bench`, if it ran.
pub fn median_ns(id: &str) -> Option<f64> {
    let path = criterion_dir()?.join(id).join("new/estimates.json");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    json["median"]["point_estimate"].as_f64()
}

/// Prints `id: median` for each benchmark that ran, in the given order.
pub fn print_medians(ids: &[&str]) {
    println!("medians:");
    for id in ids {
        if let Some(ns) = median_ns(id) {
            let (v, unit) = match ns {
                n if n >= 1e6 => (n / 1e6, "ms"),
                n if n >= 1e3 => (n / 1e3, "µs"),
                n => (n, "ns"),
            };
            println!("  {id:42} {v:.3} {unit}");
        }
    }
}

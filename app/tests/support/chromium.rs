//! Headless Chromium for the tests of the pages nbh serves or writes (Debian's `chromium`,
//! installed in CI by `.ci/replay-deps.sh`). A test that needs it runs under a libtest-mimic
//! harness and is reported as ignored, with what it needs, when Chromium is missing outside CI.

use std::path::Path;
use std::process::Command;

/// The Chromium on this machine, if any.
pub fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser"]
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success()))
}

/// Whether this is CI, where a missing Chromium fails the test instead of skipping it.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// What to tell when Chromium is missing.
pub const NEEDS: &str = "needs chromium (apt-get install chromium)";
pub const MISSING: &str = "no chromium: install it with `apt-get install chromium` (CI does, in .ci/replay-deps.sh)";

/// Loads `url` in headless Chromium (a fresh profile in `dir`), lets its scripts run (for
/// `budget_ms` of virtual time, if given: pages that poll or animate) and returns the DOM;
/// panics with Chromium's log if it fails or a script throws.
pub fn dump_dom(browser: &str, url: &str, dir: &Path, budget_ms: Option<u32>) -> String {
    let mut command = Command::new(browser);
    command
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", dir.join("profile").display()));
    if let Some(ms) = budget_ms {
        command.arg(format!("--virtual-time-budget={ms}"));
    }
    let out = command.arg("--dump-dom").arg(url).output().expect("run chromium");
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "chromium failed:\n{log}");
    assert!(!log.contains("Uncaught"), "JavaScript error:\n{log}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

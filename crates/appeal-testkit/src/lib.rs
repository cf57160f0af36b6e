//! Test helpers shared by appeal's crates (a dev-dependency only).
//!
//! The project's real-data tests read `../shared/data` next to the repository when it exists (CI
//! has it; a user's clone does not). Every such test calls [`shared_data`] and returns early, with
//! a printed reason, when it is absent — so the suite passes on a fresh clone and still exercises
//! the real maps where they are.

use std::path::PathBuf;

/// The repository root (the workspace directory).
pub fn workspace_root() -> PathBuf {
    // crates/appeal-testkit → ../..
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the workspace root exists")
}

/// `../shared/data/<rel>` next to the repository, or `$APPEAL_SHARED/data/<rel>` when that
/// variable is set. `None`, after printing why, when it is absent: the caller skips its test.
pub fn shared_data(rel: &str) -> Option<PathBuf> {
    let base = match std::env::var_os("APPEAL_SHARED") {
        Some(dir) => PathBuf::from(dir),
        None => workspace_root().join("../shared"),
    };
    let path = base.join("data").join(rel);
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "skipping: {} is absent (shared data is optional; set APPEAL_SHARED to point at it)",
            path.display()
        );
        None
    }
}

/// The interpreter of `$APPEAL_PYTHON` when it can import every module of `imports` (Python
/// `import` syntax, e.g. `"rosbags.typesys, numpy"`): the interop tests run their checks against
/// the pinned packages of `scripts/interop/requirements.txt` with it. `None`, after printing why,
/// when it is unset or lacks a module: the caller skips its test, unless
/// `APPEAL_REQUIRE_INTEROP=1` (CI), where this panics instead.
pub fn interop_python(imports: &str) -> Option<std::ffi::OsString> {
    let required = std::env::var("APPEAL_REQUIRE_INTEROP").is_ok_and(|v| v == "1");
    let skip = |why: String| {
        assert!(!required, "APPEAL_REQUIRE_INTEROP=1 but {why}");
        eprintln!("skipped: {why} (see scripts/interop/requirements.txt)");
        None
    };
    let python = match std::env::var_os("APPEAL_PYTHON") {
        Some(p) if !p.is_empty() => p,
        _ => return skip("APPEAL_PYTHON is not set".into()),
    };
    let probe = std::process::Command::new(&python)
        .args(["-c", &format!("import {imports}")])
        .output();
    match probe {
        Ok(out) if out.status.success() => Some(python),
        Ok(out) => skip(format!(
            "APPEAL_PYTHON={python:?} cannot import {imports}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )),
        Err(e) => skip(format!("APPEAL_PYTHON={python:?} does not run: {e}")),
    }
}

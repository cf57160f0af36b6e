//! What the command-line tests share: running the `appeal` binary built for them.

use std::process::{Command, Output};

/// Runs `appeal ARGS…` and waits for it.
pub fn appeal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_appeal"))
        .args(args)
        .output()
        .expect("the appeal binary runs")
}

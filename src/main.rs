//! `appeal`: the command-line front of the APPEAL robot control architecture.
//!
//! Thin on purpose: every verb parses its arguments, calls the library crates and prints. Errors
//! are `anyhow` with context here and nowhere else; bad input exits with status 2.

mod cmd;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cmd::Cli::parse();
    match cmd::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes, each once: many of the library errors already name their cause in
/// their own message (so that they read well alone), and the chain would repeat it.
fn message(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::message;
    use anyhow::Context;

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = Err::<(), _>(io)
            .context("cannot read x.toml: no such file")
            .context("cannot set up the scenario")
            .unwrap_err();
        assert_eq!(
            message(&e),
            "cannot set up the scenario: cannot read x.toml: no such file"
        );
        let e = Err::<(), _>(std::io::Error::other("disk full"))
            .context("cannot write out.csv")
            .unwrap_err();
        assert_eq!(message(&e), "cannot write out.csv: disk full");
    }
}

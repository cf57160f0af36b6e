//! The zenoh flags, as zenoh's own tools take them, and Ctrl-C for the verbs that use them.

use anyhow::Context;
use appeal_zenoh::{Keys, Mode, SessionOptions};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// How to reach the robot (or, for `robot serve`, how to be reached) over zenoh.
#[derive(Debug, Clone, clap::Args)]
pub struct ZenohArgs {
    /// Connect to this zenoh endpoint, e.g. tcp/127.0.0.1:7447 (repeatable).
    #[arg(long = "zenoh", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Listen on this zenoh endpoint (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// A zenoh JSON5 config file for everything else (flags override it).
    #[arg(long, value_name = "FILE.json5")]
    pub zenoh_config: Option<PathBuf>,
    /// peer (default) or client (through a zenoh router).
    #[arg(long, value_name = "MODE", value_parser = ["peer", "client"])]
    pub zenoh_mode: Option<String>,
    /// Prefix of the topics, as zenoh-bridge-ros2dds's --namespace (e.g. bot1: bot1/cmd_vel).
    #[arg(long, value_name = "NS", default_value = "")]
    pub namespace: String,
    /// Turn zenoh's multicast scouting on (off by default: only the given endpoints).
    #[arg(long)]
    pub multicast_scouting: bool,
}

impl ZenohArgs {
    /// The session options; with no endpoint and no config file, `default_listen` or
    /// `default_connect`.
    pub fn session(
        &self,
        default_listen: Option<&str>,
        default_connect: Option<&str>,
    ) -> SessionOptions {
        let mut connect = self.connect.clone();
        let mut listen = self.listen.clone();
        if connect.is_empty() && listen.is_empty() && self.zenoh_config.is_none() {
            listen.extend(default_listen.map(str::to_owned));
            connect.extend(default_connect.map(str::to_owned));
        }
        SessionOptions {
            mode: self.zenoh_mode.as_deref().map(|m| {
                if m == "client" {
                    Mode::Client
                } else {
                    Mode::Peer
                }
            }),
            connect,
            listen,
            config_file: self.zenoh_config.clone(),
            multicast_scouting: self.multicast_scouting,
        }
    }

    pub fn keys(&self) -> anyhow::Result<Keys> {
        Ok(Keys::new(&self.namespace)?)
    }
}

/// The default robot endpoint (zenoh's usual port, loopback only).
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// The default endpoint of `appeal projection serve` (the next port, loopback only).
pub const PROJECTION_ENDPOINT: &str = "tcp/127.0.0.1:7448";

/// A flag set on Ctrl-C (SIGINT) or SIGTERM, saying `interrupted: stopping {what}`; a second
/// Ctrl-C exits at once.
pub fn interrupt_flag(what: &'static str) -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let set = Arc::clone(&flag);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the signal handler")?;
    std::thread::Builder::new()
        .name("ctrl-c".into())
        .spawn(move || {
            rt.block_on(async {
                let mut term =
                    tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
                loop {
                    let term_recv = async {
                        match term.as_mut() {
                            Some(t) => t.recv().await,
                            None => std::future::pending().await,
                        }
                    };
                    tokio::select! {
                        _ = tokio::signal::ctrl_c() => {}
                        _ = term_recv => {}
                    }
                    if set.swap(true, Ordering::SeqCst) {
                        eprintln!("interrupted again: exiting");
                        std::process::exit(130);
                    }
                    eprintln!("interrupted: stopping {what}");
                }
            });
        })
        .context("cannot start the signal handler")?;
    Ok(flag)
}

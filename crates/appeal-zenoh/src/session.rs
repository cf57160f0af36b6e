//! A zenoh session from command-line style options, as zenoh's own tools take them.
//!
//! `connect` endpoints are dialled, `listen` endpoints bound, anything else comes from a zenoh
//! JSON5 config file. Multicast scouting is off unless asked for: on a robot network a session
//! should reach exactly the endpoints it was given, not whatever answers on the LAN.

use crate::ZenohError;
use std::path::PathBuf;
use zenoh::{Config, Session, Wait};

/// Peer or client (zenoh's `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Talks directly to the peers it connects to or that connect to it.
    #[default]
    Peer,
    /// Goes through one zenoh router (`zenohd`, or a bridge's router).
    Client,
}

/// How to open the session. Flags override the config file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SessionOptions {
    pub mode: Option<Mode>,
    /// Endpoints to connect to, e.g. `tcp/127.0.0.1:7447`.
    pub connect: Vec<String>,
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// A zenoh JSON5 config file (zenoh's own format), read first.
    pub config_file: Option<PathBuf>,
    /// Multicast scouting on. Off by default; a config file that mentions `multicast` keeps its
    /// own setting.
    pub multicast_scouting: bool,
}

impl SessionOptions {
    /// Connects to one endpoint, nothing else.
    pub fn connect_to(endpoint: &str) -> Self {
        SessionOptions {
            connect: vec![endpoint.to_owned()],
            ..SessionOptions::default()
        }
    }

    /// Listens on one endpoint, nothing else.
    pub fn listen_on(endpoint: &str) -> Self {
        SessionOptions {
            listen: vec![endpoint.to_owned()],
            ..SessionOptions::default()
        }
    }

    /// The zenoh config: the file (if any), then the flags. Unless the file says otherwise,
    /// multicast scouting is `multicast_scouting` and nothing is listened on but `listen`.
    pub fn config(&self) -> Result<Config, ZenohError> {
        let (mut config, file_text) = match &self.config_file {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| ZenohError::ConfigFile {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                let config = Config::from_file(path).map_err(|e| ZenohError::ConfigFile {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                (config, text)
            }
            None => (Config::default(), String::new()),
        };
        if !file_text.contains("multicast") {
            let on = if self.multicast_scouting {
                "true"
            } else {
                "false"
            };
            insert(&mut config, "scouting/multicast/enabled", on)?;
        }
        if let Some(mode) = self.mode {
            let m = match mode {
                Mode::Peer => r#""peer""#,
                Mode::Client => r#""client""#,
            };
            insert(&mut config, "mode", m)?;
        }
        // zenoh's peers listen on every interface by default; ours only where told to.
        if self.listen.is_empty() && !file_text.contains("listen") {
            insert(&mut config, "listen/endpoints", "[]")?;
        }
        for (key, endpoints) in [
            ("connect/endpoints", &self.connect),
            ("listen/endpoints", &self.listen),
        ] {
            if endpoints.is_empty() {
                continue;
            }
            for e in endpoints {
                check_endpoint(e)?;
            }
            let json = serde_json_array(endpoints);
            insert(&mut config, key, &json)?;
        }
        Ok(config)
    }

    /// Opens the session (blocking; binds the listen endpoints before it returns).
    pub fn open(&self) -> Result<Session, ZenohError> {
        let config = self.config()?;
        zenoh::open(config).wait().map_err(|e| ZenohError::Open {
            what: self.describe(),
            message: e.to_string(),
        })
    }

    fn describe(&self) -> String {
        let mut parts = Vec::new();
        if !self.connect.is_empty() {
            parts.push(format!("connect {}", self.connect.join(", ")));
        }
        if !self.listen.is_empty() {
            parts.push(format!("listen {}", self.listen.join(", ")));
        }
        if let Some(p) = &self.config_file {
            parts.push(format!("config {}", p.display()));
        }
        if parts.is_empty() {
            "default config".to_owned()
        } else {
            parts.join("; ")
        }
    }
}

fn insert(config: &mut Config, key: &str, value: &str) -> Result<(), ZenohError> {
    config
        .insert_json5(key, value)
        .map_err(|e| ZenohError::Setting {
            key: key.to_owned(),
            message: e.to_string(),
        })
}

/// A zenoh endpoint is `<protocol>/<address>[?metadata][#config]`; checked with zenoh's parser.
fn check_endpoint(e: &str) -> Result<(), ZenohError> {
    let bad = |message: String| ZenohError::Endpoint {
        endpoint: e.to_owned(),
        message,
    };
    let parsed: zenoh::config::EndPoint = e
        .parse()
        .map_err(|err: zenoh::Error| bad(err.to_string()))?;
    let proto = parsed.protocol();
    if !matches!(
        proto.as_str(),
        "tcp" | "udp" | "tls" | "quic" | "ws" | "unixsock-stream"
    ) {
        return Err(bad(format!("unknown protocol `{}`", proto.as_str())));
    }
    if parsed.address().as_str().is_empty() {
        return Err(bad("no address".to_owned()));
    }
    Ok(())
}

fn serde_json_array(items: &[String]) -> String {
    let quoted: Vec<String> = items
        .iter()
        .map(|s| format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\"")))
        .collect();
    format!("[{}]", quoted.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_checked() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        for bad in ["127.0.0.1:7447", "tcp", "foo/1.2.3.4:1", ""] {
            assert!(
                matches!(check_endpoint(bad), Err(ZenohError::Endpoint { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn flags_reach_the_config() {
        let opts = SessionOptions {
            mode: Some(Mode::Client),
            connect: vec!["tcp/127.0.0.1:7001".into()],
            listen: vec!["tcp/127.0.0.1:7002".into()],
            ..SessionOptions::default()
        };
        let c = opts.config().unwrap();
        assert_eq!(c.get_json("mode").unwrap(), r#""client""#);
        assert!(
            c.get_json("connect/endpoints")
                .unwrap()
                .contains("127.0.0.1:7001")
        );
        assert!(
            c.get_json("listen/endpoints")
                .unwrap()
                .contains("127.0.0.1:7002")
        );
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
    }

    #[test]
    fn bad_config_files_are_errors() {
        let dir = std::env::temp_dir().join(format!("appeal-zenoh-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.json5");
        std::fs::write(&bad, "{ mode: peer, ").unwrap();
        let unknown = dir.join("unknown.json5");
        std::fs::write(&unknown, "{ no_such_setting: 1 }").unwrap();
        let good = dir.join("good.json5");
        std::fs::write(&good, r#"{ mode: "client" }"#).unwrap();
        for path in [bad, unknown, dir.join("missing.json5")] {
            let opts = SessionOptions {
                config_file: Some(path.clone()),
                ..SessionOptions::default()
            };
            match opts.config() {
                Err(ZenohError::ConfigFile { path: p, .. }) => assert_eq!(p, path),
                other => panic!("{}: {other:?}", path.display()),
            }
        }
        let opts = SessionOptions {
            config_file: Some(good),
            ..SessionOptions::default()
        };
        assert_eq!(
            opts.config().unwrap().get_json("mode").unwrap(),
            r#""client""#
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

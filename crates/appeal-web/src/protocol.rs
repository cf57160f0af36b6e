//! The wire protocol between the page and the server: commands in, state out, all JSON.
//!
//! Commands are the same on both transports: `POST /api/command` takes one as its body, the
//! WebSocket `/ws` takes one per text message (optionally with a `"req"` number, echoed in the
//! reply so a client can match replies to requests). They are tagged by `"cmd"`:
//!
//! ```json
//! {"cmd": "add_task", "x": 12.5, "y": 3.0, "name": "printer"}
//! {"cmd": "add_goal", "goal": "g3"}
//! {"cmd": "cancel", "id": 4}
//! {"cmd": "pause"}   {"cmd": "resume"}
//! {"cmd": "speed", "factor": 10}
//! {"cmd": "policy", "name": "random"}
//! {"cmd": "reorder"}
//! ```
//!
//! Unknown commands and unknown fields are errors: the input comes from anyone who can reach the
//! port, and a typo that silently did nothing would be worse than a clear refusal.
//!
//! Out of the server come JSON messages (each with its `type`): `state` (at the publish rate), `plan` (when
//! the HTN plan changed), `reply` and `error` (to the viewer that sent a command).

use crate::error::ApiError;
use serde::{Deserialize, Serialize};

/// Longest task name accepted, in characters.
pub const MAX_NAME_CHARS: usize = 64;

/// Fastest simulation speed, × real time.
pub const MAX_SPEED: f64 = 50.0;
/// Slowest simulation speed, × real time.
pub const MIN_SPEED: f64 = 0.1;

/// One command from a viewer.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(tag = "cmd", rename_all = "snake_case", deny_unknown_fields)]
pub enum Command {
    /// Add a navigation task to a point of the map (metres, map frame).
    AddTask {
        x: f64,
        y: f64,
        #[serde(default)]
        name: Option<String>,
    },
    /// Add a navigation task to a named goal of the goals file.
    AddGoal { goal: String },
    /// Cancel a queued or running task.
    Cancel { id: u64 },
    /// Stop simulated time (the robot stands still; commands are still taken).
    Pause,
    /// Let simulated time run again.
    Resume,
    /// Simulated seconds per wall-clock second, [`MIN_SPEED`]..=[`MAX_SPEED`].
    Speed { factor: f64 },
    /// Switch the expansion policy (takes effect at the next MDPgoto expansion).
    Policy { name: String },
    /// Reorder the queued tasks by projected time: the order with the least projected total
    /// from where the running task ends (or the robot is), as `appeal run --order projected`.
    Reorder,
}

impl Command {
    /// The command's tag, for replies.
    pub fn tag(&self) -> &'static str {
        match self {
            Command::AddTask { .. } => "add_task",
            Command::AddGoal { .. } => "add_goal",
            Command::Cancel { .. } => "cancel",
            Command::Pause => "pause",
            Command::Resume => "resume",
            Command::Speed { .. } => "speed",
            Command::Policy { .. } => "policy",
            Command::Reorder => "reorder",
        }
    }
}

/// The tags of every command, for error messages.
pub const COMMAND_TAGS: [&str; 8] = [
    "add_task", "add_goal", "cancel", "pause", "resume", "speed", "policy", "reorder",
];

/// The body of `POST /api/tasks`: a point or a named goal.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskRequest {
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub name: Option<String>,
    pub goal: Option<String>,
}

impl TaskRequest {
    /// The command this request stands for.
    pub fn into_command(self) -> Result<Command, ApiError> {
        match (self.x, self.y, self.goal) {
            (Some(x), Some(y), None) => Ok(Command::AddTask {
                x,
                y,
                name: self.name,
            }),
            (None, None, Some(goal)) if self.name.is_none() => Ok(Command::AddGoal { goal }),
            _ => Err(ApiError::BadField(
                "give either `x` and `y` (metres, map frame; optional `name`) or `goal` (a goal's name)"
                    .into(),
            )),
        }
    }
}

/// The fields a command takes besides `cmd`.
fn fields_of(tag: &str) -> &'static [&'static str] {
    match tag {
        "add_task" => &["x", "y", "name"],
        "add_goal" => &["goal"],
        "cancel" => &["id"],
        "speed" => &["factor"],
        "policy" => &["name"],
        _ => &[],
    }
}

/// Parses a command from JSON text; `Err` carries a message that says what was wrong and where.
pub fn parse_command(text: &[u8]) -> Result<Command, ApiError> {
    let value: serde_json::Value = serde_json::from_slice(text).map_err(|e| {
        ApiError::BadJson(format!(
            "{e}; send one JSON object such as {{\"cmd\": \"pause\"}}"
        ))
    })?;
    command_from_value(value)
}

/// The command in a parsed JSON value.
pub fn command_from_value(value: serde_json::Value) -> Result<Command, ApiError> {
    let Some(obj) = value.as_object() else {
        return Err(ApiError::BadJson(
            "a command is a JSON object such as {\"cmd\": \"pause\"}".into(),
        ));
    };
    match obj.get("cmd") {
        None => return Err(ApiError::UnknownCommand("missing field `cmd`".into())),
        Some(serde_json::Value::String(tag)) if !COMMAND_TAGS.contains(&tag.as_str()) => {
            return Err(ApiError::UnknownCommand(format!(
                "unknown command `{}`; expected one of {}",
                truncate(tag, 40),
                COMMAND_TAGS.join(", ")
            )));
        }
        Some(serde_json::Value::String(tag)) => {
            // serde's `deny_unknown_fields` does not cover the unit variants of a tagged enum.
            let allowed = fields_of(tag);
            if let Some(k) = obj
                .keys()
                .find(|k| *k != "cmd" && !allowed.contains(&k.as_str()))
            {
                let takes = if allowed.is_empty() {
                    "it takes no fields".to_owned()
                } else {
                    format!("its fields are {}", allowed.join(", "))
                };
                return Err(ApiError::BadField(format!(
                    "unknown field `{}` for `{tag}`; {takes}",
                    truncate(k, 40)
                )));
            }
        }
        Some(_) => return Err(ApiError::UnknownCommand("`cmd` must be a string".into())),
    }
    serde_json::from_value(value).map_err(|e| ApiError::BadField(e.to_string()))
}

/// Parses a WebSocket text message: a command, optionally with a numeric `"req"` to echo.
pub fn parse_socket_message(text: &str) -> (Option<u64>, Result<Command, ApiError>) {
    let mut value: serde_json::Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            return (
                None,
                Err(ApiError::BadJson(format!(
                    "{e}; send one JSON object such as {{\"cmd\": \"pause\"}}"
                ))),
            );
        }
    };
    let req = match value.as_object_mut().and_then(|o| o.remove("req")) {
        None => None,
        Some(serde_json::Value::Number(n)) if n.as_u64().is_some() => n.as_u64(),
        Some(_) => {
            return (
                None,
                Err(ApiError::BadField(
                    "`req` must be a non-negative integer".into(),
                )),
            );
        }
    };
    (req, command_from_value(value))
}

/// Checks a task name: at most [`MAX_NAME_CHARS`] characters, no control characters.
pub fn check_name(name: &str) -> Result<String, ApiError> {
    let name = name.trim();
    if name.chars().count() > MAX_NAME_CHARS {
        return Err(ApiError::BadField(format!(
            "task name is longer than {MAX_NAME_CHARS} characters"
        )));
    }
    if name.chars().any(char::is_control) {
        return Err(ApiError::BadField(
            "task name contains control characters".into(),
        ));
    }
    Ok(name.to_owned())
}

/// At most `n` characters of `s`, for quoting untrusted text in messages.
pub fn truncate(s: &str, n: usize) -> String {
    let mut out: String = s.chars().take(n).filter(|c| !c.is_control()).collect();
    if s.chars().count() > n {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_parse_by_tag() {
        assert_eq!(
            parse_command(br#"{"cmd":"pause"}"#).unwrap(),
            Command::Pause
        );
        assert_eq!(
            parse_command(br#"{"cmd":"add_task","x":1.5,"y":2}"#).unwrap(),
            Command::AddTask {
                x: 1.5,
                y: 2.0,
                name: None
            }
        );
        assert_eq!(
            parse_command(br#"{"cmd":"speed","factor":10}"#).unwrap(),
            Command::Speed { factor: 10.0 }
        );
    }

    #[test]
    fn bad_commands_say_what_is_wrong() {
        let e = parse_command(br#"{"cmd":"fly","to":"moon"}"#).unwrap_err();
        assert!(matches!(e, ApiError::UnknownCommand(_)));
        assert!(e.to_string().contains("unknown command `fly`"), "{e}");
        let e = parse_command(br#"{"cmd":"pause","now":true}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `now`"), "{e}");
        let e = parse_command(br#"{"cmd":"add_task","x":"left","y":1}"#).unwrap_err();
        assert!(matches!(e, ApiError::BadField(_)), "{e}");
        let e = parse_command(b"{\"cmd\": \"pause\"").unwrap_err();
        assert!(matches!(e, ApiError::BadJson(_)));
        assert!(e.to_string().contains("line 1"), "{e}");
        assert!(matches!(
            parse_command(b"[1,2]").unwrap_err(),
            ApiError::BadJson(_)
        ));
        assert!(matches!(
            parse_command(b"{}").unwrap_err(),
            ApiError::UnknownCommand(_)
        ));
    }

    #[test]
    fn socket_messages_carry_an_optional_request_number() {
        let (req, cmd) = parse_socket_message(r#"{"req":7,"cmd":"resume"}"#);
        assert_eq!((req, cmd.unwrap()), (Some(7), Command::Resume));
        let (req, cmd) = parse_socket_message(r#"{"req":"x","cmd":"resume"}"#);
        assert!(req.is_none() && cmd.is_err());
    }

    #[test]
    fn task_requests_are_a_point_or_a_goal() {
        let r = TaskRequest {
            goal: Some("g1".into()),
            ..TaskRequest::default()
        };
        assert_eq!(
            r.into_command().unwrap(),
            Command::AddGoal { goal: "g1".into() }
        );
        let r = TaskRequest {
            x: Some(1.0),
            goal: Some("g1".into()),
            ..TaskRequest::default()
        };
        assert!(r.into_command().is_err());
    }

    #[test]
    fn names_are_checked() {
        assert_eq!(check_name("  printer ").unwrap(), "printer");
        assert!(check_name(&"x".repeat(65)).is_err());
        assert!(check_name("a\u{7}b").is_err());
        assert_eq!(truncate("abcdef", 3), "abc…");
    }
}

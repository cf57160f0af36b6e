//! Errors: [`ApiError`] for what a viewer sent (a 4xx, or an `error` message on the socket), and
//! [`SetupError`] for what keeps the server from starting.
//!
//! Every API error carries a stable machine-readable `code` and a sentence for a person, which the
//! page shows as it is; so messages say what was wrong and what to do instead.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use thiserror::Error;

/// Why the server refused a request. The robot and its current task are never affected.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ApiError {
    /// The body or message is not JSON, or not a JSON object.
    #[error("malformed JSON: {0}")]
    BadJson(String),
    /// `cmd` is missing or names no command.
    #[error("{0}")]
    UnknownCommand(String),
    /// A field is missing, has the wrong type, or is out of range.
    #[error("invalid command: {0}")]
    BadField(String),
    /// The goal cannot be used: off the map, in or too near a wall, unreachable.
    #[error("{0}")]
    BadGoal(String),
    /// No goal of that name in the goals file.
    #[error("no goal named `{name}`; the goals are {known}")]
    UnknownGoal { name: String, known: String },
    /// No queued or running task with that id.
    #[error("no queued or running task {0} (it may have finished already)")]
    UnknownTask(u64),
    /// The task queue is full.
    #[error("the task queue is full ({0} tasks); wait for tasks to finish or cancel some")]
    QueueFull(usize),
    /// The expansion policy cannot be made.
    #[error("{0}")]
    BadPolicy(String),
    /// The body or message is larger than the limit.
    #[error("request too large: the limit is {0} bytes")]
    TooLarge(usize),
    /// No such page or endpoint.
    #[error("no such resource `{0}`; the page is at /")]
    NotFound(String),
    /// The HTTP method is not accepted here.
    #[error("method not allowed here")]
    MethodNotAllowed,
    /// A request from a page of another site (cross-site request forgery guard).
    #[error("requests from other sites are refused (Origin {0})")]
    Forbidden(String),
    /// The server has an access token and the request does not carry it (or a wrong one).
    #[error("{0}")]
    Unauthorized(String),
    /// The body is not declared as JSON.
    #[error("send the command as JSON with the header `Content-Type: application/json`")]
    NotJson,
    /// Too many viewers connected.
    #[error("too many viewers connected (limit {0}); close a page and reload")]
    TooManyViewers(usize),
    /// The simulation has stopped (it should not; the server log says why).
    #[error("the simulation is not running: {0}")]
    Unavailable(String),
}

impl ApiError {
    /// A stable identifier of the kind of error.
    pub fn code(&self) -> &'static str {
        match self {
            ApiError::BadJson(_) => "bad_json",
            ApiError::UnknownCommand(_) => "unknown_command",
            ApiError::BadField(_) => "bad_field",
            ApiError::BadGoal(_) => "bad_goal",
            ApiError::UnknownGoal { .. } => "unknown_goal",
            ApiError::UnknownTask(_) => "unknown_task",
            ApiError::QueueFull(_) => "queue_full",
            ApiError::BadPolicy(_) => "bad_policy",
            ApiError::TooLarge(_) => "too_large",
            ApiError::NotFound(_) => "not_found",
            ApiError::MethodNotAllowed => "method_not_allowed",
            ApiError::Forbidden(_) => "forbidden",
            ApiError::Unauthorized(_) => "unauthorized",
            ApiError::NotJson => "not_json",
            ApiError::TooManyViewers(_) => "too_many_viewers",
            ApiError::Unavailable(_) => "unavailable",
        }
    }

    /// The HTTP status of the error.
    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::BadJson(_) | ApiError::UnknownCommand(_) | ApiError::BadField(_) => {
                StatusCode::BAD_REQUEST
            }
            ApiError::BadGoal(_) | ApiError::BadPolicy(_) => StatusCode::UNPROCESSABLE_ENTITY,
            ApiError::UnknownGoal { .. } | ApiError::UnknownTask(_) | ApiError::NotFound(_) => {
                StatusCode::NOT_FOUND
            }
            ApiError::QueueFull(_) => StatusCode::CONFLICT,
            ApiError::TooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            ApiError::Forbidden(_) => StatusCode::FORBIDDEN,
            ApiError::Unauthorized(_) => StatusCode::UNAUTHORIZED,
            ApiError::NotJson => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ApiError::TooManyViewers(_) | ApiError::Unavailable(_) => {
                StatusCode::SERVICE_UNAVAILABLE
            }
        }
    }

    /// The JSON body of the error.
    pub fn body(&self) -> ErrorBody {
        ErrorBody {
            error: ErrorDetail {
                code: self.code(),
                status: self.status().as_u16(),
                message: self.to_string(),
            },
        }
    }
}

/// `{"error": {"code": …, "status": …, "message": …}}`
#[derive(Clone, Debug, Serialize)]
pub struct ErrorBody {
    pub error: ErrorDetail,
}

#[derive(Clone, Debug, Serialize)]
pub struct ErrorDetail {
    pub code: &'static str,
    pub status: u16,
    pub message: String,
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut r = (self.status(), axum::Json(self.body())).into_response();
        if matches!(self, ApiError::Unauthorized(_)) {
            r.headers_mut().insert(
                axum::http::header::WWW_AUTHENTICATE,
                axum::http::HeaderValue::from_static("Bearer realm=\"appeal\""),
            );
        }
        r
    }
}

/// Why the server could not start.
#[derive(Debug, Error)]
pub enum SetupError {
    #[error("the execution layer's configuration is invalid: {0}")]
    Agent(#[from] appeal_agent::ConfigError),
    #[error("cannot place the simulated robot: {0}")]
    Sim(#[from] appeal_sim::SimError),
    #[error("the robot does not answer: {0}")]
    Robot(String),
    #[error("the start pose ({x:.2}, {y:.2}) cannot be used: {reason}")]
    Start { x: f64, y: f64, reason: String },
    #[error("expansion policy `{name}`: {reason}")]
    Policy { name: String, reason: String },
    #[error("speed {0} is outside {min}..={max} × real time", min = crate::protocol::MIN_SPEED, max = crate::protocol::MAX_SPEED)]
    Speed(f64),
    #[error("publish rate {0} Hz is outside 10..=60 Hz")]
    PublishRate(f64),
    #[error("the access token cannot be used: {0}")]
    Token(String),
    #[error(
        "allowed origin `{0}` is not of the form scheme://host[:port] (e.g. http://robot.lan:8080)"
    )]
    Origin(String),
    #[error(
        "listening on {0} lets anyone on the network steer the robot: give an access token (appeal serve generates one)"
    )]
    NeedsToken(std::net::SocketAddr),
    #[error("cannot draw the map layers: {0}")]
    Picture(String),
    #[error("cannot record: {0}")]
    Record(#[from] appeal_record::RecordError),
    #[error("cannot listen on {addr}: {source}; is another server using the port? try --port 0")]
    Bind {
        addr: std::net::SocketAddr,
        source: std::io::Error,
    },
    #[error("cannot start the async runtime: {0}")]
    Runtime(std::io::Error),
    #[error("cannot start the simulation thread: {0}")]
    Thread(std::io::Error),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_map_to_client_statuses() {
        assert_eq!(ApiError::BadJson("x".into()).status(), 400);
        assert_eq!(ApiError::BadGoal("x".into()).status(), 422);
        assert_eq!(ApiError::UnknownTask(3).status(), 404);
        assert_eq!(ApiError::TooLarge(10).status(), 413);
        let body = serde_json::to_value(ApiError::QueueFull(5).body()).unwrap();
        assert_eq!(body["error"]["code"], "queue_full");
        assert_eq!(body["error"]["status"], 409);
    }
}

//! The HTTP and WebSocket endpoints.
//!
//! | method and path | what |
//! | --- | --- |
//! | `GET /` `/app.js` `/style.css` `/favicon.svg` | the page (embedded) |
//! | `GET /map.png` `/segmentation.png` | the map layers |
//! | `GET /api/map` | map, goals, robot, policies ([`crate::assets::MapInfo`]) |
//! | `GET /api/state` | the latest state message |
//! | `GET /api/plan` `/api/plan.txt` | the full HTN plan of the current (or last) task |
//! | `POST /api/command` | one command ([`crate::protocol::Command`]) |
//! | `POST /api/tasks` | `{"x", "y", "name"?}` or `{"goal"}`: add a task (201) |
//! | `DELETE /api/tasks/{id}` | cancel a queued or running task |
//! | `GET /api/stats` | viewers; frames queued, dropped, skipped; stalled viewers closed |
//! | `GET /ws` | WebSocket: `state` and `plan` messages out, commands in |
//!
//! Before any handler, [`crate::access`] checks `Origin` (403) and, when the server has a token,
//! the token (401): the page's own files are open, viewing needs it unless `public_view`,
//! commands always. Every error is `{"error": {"code", "status", "message"}}` with a 4xx status
//! (or, on the socket, `{"type": "error", "req", "code", "message"}`); nothing a viewer sends can
//! stop the server or the robot's current task. POSTs must say `Content-Type: application/json`, so a
//! plain HTML form of another site cannot post one either.

use crate::access::{Need, Rights};
use crate::app::AppState;
use crate::assets::{APP_JS, FAVICON_SVG, INDEX_HTML, STYLE_CSS};
use crate::error::ApiError;
use crate::protocol::{Command, MAX_SPEED, MIN_SPEED, TaskRequest, check_name, parse_command};
use crate::sim::{Action, Request};
use crate::viewer::viewer;
use appeal_core::Vec2;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::{DefaultBodyLimit, Extension, Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, Uri, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{delete, get, post};
use axum::{Json, Router};
use std::sync::Arc;

const CSP: &str = "default-src 'self'; img-src 'self'; style-src 'self'; script-src 'self'; connect-src 'self'; frame-ancestors 'none'";

pub(crate) fn router(app: Arc<AppState>) -> Router {
    let body_limit = app.limits.body_bytes;
    Router::new()
        .route("/", get(index))
        .route("/index.html", get(index))
        .route(
            "/app.js",
            get(|| asset("text/javascript; charset=utf-8", APP_JS)),
        )
        .route(
            "/style.css",
            get(|| asset("text/css; charset=utf-8", STYLE_CSS)),
        )
        .route("/favicon.svg", get(|| asset("image/svg+xml", FAVICON_SVG)))
        .route("/map.png", get(map_png))
        .route("/segmentation.png", get(segmentation_png))
        .route("/api/map", get(map_info))
        .route("/api/state", get(state))
        .route("/api/plan", get(plan))
        .route("/api/plan.txt", get(plan_text))
        .route("/api/command", post(command))
        .route("/api/tasks", post(add_task))
        .route("/api/tasks/{id}", delete(cancel_task))
        .route("/api/stats", get(stats))
        .route("/ws", get(socket))
        .fallback(not_found)
        .method_not_allowed_fallback(|| async { ApiError::MethodNotAllowed })
        .layer(DefaultBodyLimit::max(body_limit))
        .layer(middleware::from_fn_with_state(Arc::clone(&app), admit))
        .with_state(app)
}

/// Origin and token, before anything else (see [`crate::access`]); hands the rights on.
async fn admit(
    State(app): State<Arc<AppState>>,
    mut req: axum::extract::Request,
    next: Next,
) -> Response {
    let need = Need::of(req.method(), req.uri().path());
    match app.access.admit(need, req.headers(), req.uri().query()) {
        Ok(rights) => {
            req.extensions_mut().insert(rights);
            next.run(req).await
        }
        Err(e) => e.into_response(),
    }
}

async fn stats(State(app): State<Arc<AppState>>) -> Response {
    Json(app.stats.to_json(&app)).into_response()
}

fn headers(content_type: &'static str) -> [(header::HeaderName, HeaderValue); 4] {
    [
        (header::CONTENT_TYPE, HeaderValue::from_static(content_type)),
        (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
        (
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        ),
        (
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CSP),
        ),
    ]
}

async fn index() -> Response {
    asset("text/html; charset=utf-8", INDEX_HTML).await
}

async fn asset(content_type: &'static str, body: &'static str) -> Response {
    (headers(content_type), body).into_response()
}

async fn map_png(State(app): State<Arc<AppState>>) -> Response {
    (headers("image/png"), app.images.occupancy.clone()).into_response()
}

async fn segmentation_png(State(app): State<Arc<AppState>>) -> Response {
    (headers("image/png"), app.images.segmentation.clone()).into_response()
}

fn json_text(body: String) -> Response {
    (headers("application/json"), body).into_response()
}

async fn map_info(State(app): State<Arc<AppState>>) -> Response {
    json_text(app.map_info.clone())
}

async fn state(State(app): State<Arc<AppState>>) -> Response {
    let text = app.frames.borrow().state.as_str().to_owned();
    json_text(text)
}

async fn full_plan(app: &AppState) -> Result<Option<(appeal_htn::PlanSnapshot, String)>, ApiError> {
    let (reply, answer) = tokio::sync::oneshot::channel();
    app.requests
        .send(Request::Plan { reply })
        .map_err(|_| ApiError::Unavailable("the simulation thread has stopped".into()))?;
    answer
        .await
        .map_err(|_| ApiError::Unavailable("the simulation thread has stopped".into()))
}

async fn plan(State(app): State<Arc<AppState>>) -> Result<Response, ApiError> {
    let plan = full_plan(&app).await?.map(|(snap, _)| snap);
    Ok(Json(serde_json::json!({ "plan": plan })).into_response())
}

async fn plan_text(State(app): State<Arc<AppState>>) -> Result<Response, ApiError> {
    let text = full_plan(&app).await?.map_or_else(
        || "no plan yet: add a navigation task\n".to_owned(),
        |(_, t)| t,
    );
    Ok((headers("text/plain; charset=utf-8"), text).into_response())
}

async fn not_found(uri: Uri) -> ApiError {
    ApiError::NotFound(crate::protocol::truncate(uri.path(), 80))
}

/// The body of a POST, checked: declared as JSON, within the size limit.
fn json_body(
    app: &AppState,
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Bytes, ApiError> {
    let body = body.map_err(|e| {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::TooLarge(app.limits.body_bytes)
        } else {
            ApiError::BadJson(e.body_text())
        }
    })?;
    let is_json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"));
    if !is_json {
        return Err(ApiError::NotJson);
    }
    Ok(body)
}

async fn command(
    State(app): State<Arc<AppState>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = json_body(&app, &headers, body)?;
    let cmd = parse_command(&body)?;
    let created = matches!(cmd, Command::AddTask { .. } | Command::AddGoal { .. });
    let value = dispatch(&app, cmd).await?;
    let status = if created {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    Ok((status, Json(value)).into_response())
}

async fn add_task(
    State(app): State<Arc<AppState>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = json_body(&app, &headers, body)?;
    let req: TaskRequest = serde_json::from_slice(&body).map_err(|e| {
        if e.is_syntax() || e.is_eof() {
            ApiError::BadJson(e.to_string())
        } else {
            ApiError::BadField(e.to_string())
        }
    })?;
    let value = dispatch(&app, req.into_command()?).await?;
    Ok((StatusCode::CREATED, Json(value)).into_response())
}

async fn cancel_task(
    State(app): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id: u64 = id.parse().map_err(|_| {
        ApiError::BadField(format!(
            "task id `{}` is not a number",
            crate::protocol::truncate(&id, 20)
        ))
    })?;
    let value = dispatch(&app, Command::Cancel { id }).await?;
    Ok(Json(value).into_response())
}

/// Checks a command and hands it to the simulation thread.
pub(crate) async fn dispatch(
    app: &Arc<AppState>,
    cmd: Command,
) -> Result<serde_json::Value, ApiError> {
    let action = match cmd {
        Command::AddTask { x, y, name } => {
            let name = name.as_deref().map(check_name).transpose()?;
            let goal = Vec2::new(x, y);
            app.check_goal(goal).await?;
            Action::Add { name, goal }
        }
        Command::AddGoal { goal } => {
            let g = app.goal(&goal)?.clone();
            app.check_goal(g.position()).await?;
            Action::Add {
                goal: g.position(),
                name: Some(g.name),
            }
        }
        Command::Cancel { id } => Action::Cancel(id),
        Command::Pause => Action::Pause,
        Command::Resume => Action::Resume,
        Command::Speed { factor } => {
            if !(factor.is_finite() && (MIN_SPEED..=MAX_SPEED).contains(&factor)) {
                return Err(ApiError::BadField(format!(
                    "speed factor must be between {MIN_SPEED} and {MAX_SPEED} × real time, got {factor}"
                )));
            }
            Action::Speed(factor)
        }
        Command::Policy { name } => Action::Policy(app.policy(name).await?),
        Command::Reorder => app.reorder_by_projection().await?,
    };
    app.act(action).await
}

async fn socket(
    State(app): State<Arc<AppState>>,
    Extension(rights): Extension<Rights>,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Response {
    let upgrade = match upgrade {
        Ok(u) => u,
        Err(e) => {
            return ApiError::BadField(format!("/ws is a WebSocket endpoint: {}", e.body_text()))
                .into_response();
        }
    };
    let Some(guard) = app.join() else {
        return ApiError::TooManyViewers(app.limits.max_viewers).into_response();
    };
    let hard = app.limits.hard_message_bytes;
    upgrade
        .max_message_size(hard)
        .max_frame_size(hard)
        .on_upgrade(move |ws| viewer(app, ws, rights.command, guard))
}

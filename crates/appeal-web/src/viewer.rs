//! One WebSocket viewer: its bounded outgoing queue, its writer, and the server's frame counts.
//!
//! The simulation thread publishes each frame once into a `watch` channel and never waits for
//! anyone. Each viewer has a small queue of messages to write ([`crate::Limits::viewer_queue`])
//! and a writer task of its own; a new frame that finds the queue full is dropped for that
//! viewer alone and counted ([`Stats`], `GET /api/stats`). A viewer that accepts nothing for
//! [`crate::Limits::stall_timeout`] is disconnected. So a slow or stalled viewer sees fewer frames, and neither
//! the robot nor the other viewers notice.

use crate::app::{AppState, ViewerGuard};
use crate::error::ApiError;
use crate::protocol::parse_socket_message;
use axum::extract::ws::{Message, Utf8Bytes, WebSocket};
use futures_util::stream::SplitSink;
use futures_util::{SinkExt, StreamExt};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;
use tokio::sync::mpsc::{self, error::TrySendError};

/// What the viewers were sent, for `GET /api/stats`.
#[derive(Debug, Default)]
pub(crate) struct Stats {
    /// State messages handed to viewers' queues.
    pub frames_queued: AtomicU64,
    /// State messages not sent to a viewer because its queue was full.
    pub frames_dropped: AtomicU64,
    /// State messages a viewer's task never saw: published twice before it woke up (the `watch`
    /// channel keeps only the latest).
    pub frames_skipped: AtomicU64,
    /// Viewers disconnected because they accepted nothing for the stall timeout.
    pub stalled_closed: AtomicU64,
}

impl Stats {
    pub fn to_json(&self, app: &AppState) -> serde_json::Value {
        serde_json::json!({
            "viewers": app.viewers.load(Ordering::SeqCst),
            "max_viewers": app.limits.max_viewers,
            "viewer_queue": app.limits.viewer_queue,
            "frames_queued": self.frames_queued.load(Ordering::Relaxed),
            "frames_dropped": self.frames_dropped.load(Ordering::Relaxed),
            "frames_skipped": self.frames_skipped.load(Ordering::Relaxed),
            "stalled_viewers_closed": self.stalled_closed.load(Ordering::Relaxed),
        })
    }
}

pub(crate) fn socket_error(req: Option<u64>, e: &ApiError) -> String {
    serde_json::json!({
        "type": "error",
        "req": req,
        "code": e.code(),
        "status": e.status().as_u16(),
        "message": e.to_string(),
    })
    .to_string()
}

/// Writes the queue to the socket until the queue closes or the viewer stops accepting.
async fn write_out(
    mut sink: SplitSink<WebSocket, Message>,
    mut queue: mpsc::Receiver<Utf8Bytes>,
    app: Arc<AppState>,
    _guard: ViewerGuard,
) {
    let stall = app.limits.stall_timeout;
    while let Some(text) = queue.recv().await {
        match tokio::time::timeout(stall, sink.send(Message::Text(text))).await {
            Ok(Ok(())) => {}
            Ok(Err(_)) => return,
            Err(_) => {
                app.stats.stalled_closed.fetch_add(1, Ordering::Relaxed);
                return;
            }
        }
    }
    let _ = tokio::time::timeout(Duration::from_secs(1), sink.close()).await;
}

/// Offers a frame to the viewer's queue without waiting: `Some(false)` when the queue is full,
/// `None` when the viewer is gone.
fn offer(outbox: &mpsc::Sender<Utf8Bytes>, text: Utf8Bytes) -> Option<bool> {
    match outbox.try_send(text) {
        Ok(()) => Some(true),
        Err(TrySendError::Full(_)) => Some(false),
        Err(TrySendError::Closed(_)) => None,
    }
}

/// One viewer: the latest state (and plan, when it changed) whenever there is a new one, and the
/// answers to its commands. `can_command`: whether it presented the access token.
pub(crate) async fn viewer(
    app: Arc<AppState>,
    ws: WebSocket,
    can_command: bool,
    guard: ViewerGuard,
) {
    let (sink, mut stream) = ws.split();
    let (outbox, queue) = mpsc::channel(app.limits.viewer_queue.max(1));
    tokio::spawn(write_out(sink, queue, Arc::clone(&app), guard));
    let mut frames = app.frames.clone();
    frames.mark_changed();
    let mut plan_rev = u64::MAX;
    let mut last_seq = 0;
    let hello = serde_json::json!({
        "type": "hello",
        "viewers": app.viewers.load(Ordering::SeqCst),
        "can_command": can_command,
    });
    if outbox.send(hello.to_string().into()).await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            changed = frames.changed() => {
                if changed.is_err() {
                    break;
                }
                let p = frames.borrow_and_update().clone();
                if last_seq != 0 && p.seq > last_seq + 1 {
                    app.stats.frames_skipped.fetch_add(p.seq - last_seq - 1, Ordering::Relaxed);
                }
                last_seq = p.seq;
                if !p.state.is_empty() {
                    match offer(&outbox, p.state.clone()) {
                        None => break,
                        Some(true) => {
                            app.stats.frames_queued.fetch_add(1, Ordering::Relaxed);
                        }
                        Some(false) => {
                            app.stats.frames_dropped.fetch_add(1, Ordering::Relaxed);
                            continue;
                        }
                    }
                }
                // A plan that finds the queue full is offered again with the next frame.
                if p.plan_rev != plan_rev && !p.plan.is_empty() {
                    match offer(&outbox, p.plan.clone()) {
                        None => break,
                        Some(true) => plan_rev = p.plan_rev,
                        Some(false) => {}
                    }
                }
            }
            msg = stream.next() => {
                let reply = match msg {
                    None | Some(Err(_)) => break,
                    Some(Ok(Message::Close(_))) => break,
                    Some(Ok(Message::Ping(_) | Message::Pong(_))) => continue,
                    Some(Ok(Message::Binary(_))) => socket_error(
                        None,
                        &ApiError::BadJson("binary messages are not commands; send JSON text".into()),
                    ),
                    Some(Ok(Message::Text(text))) => answer(&app, text.as_str(), can_command).await,
                };
                // Answers are never dropped: this waits (for this viewer only) for room.
                if outbox.send(reply.into()).await.is_err() {
                    break;
                }
            }
        }
    }
}

/// The answer to one socket message.
async fn answer(app: &Arc<AppState>, text: &str, can_command: bool) -> String {
    if text.len() > app.limits.message_bytes {
        return socket_error(None, &ApiError::TooLarge(app.limits.message_bytes));
    }
    let (req, cmd) = parse_socket_message(text);
    let tag = cmd.as_ref().map(|c| c.tag()).unwrap_or("");
    let result = match cmd {
        Ok(_) if !can_command => Err(ApiError::Unauthorized(format!(
            "this page may only watch: {}",
            crate::access::missing_token(crate::access::Need::Command)
        ))),
        Ok(cmd) => crate::server::dispatch(app, cmd).await,
        Err(e) => Err(e),
    };
    match result {
        Ok(value) => serde_json::json!({
            "type": "reply", "req": req, "cmd": tag, "ok": value,
        })
        .to_string(),
        Err(e) => socket_error(req, &e),
    }
}

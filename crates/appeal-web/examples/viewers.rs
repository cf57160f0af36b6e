//! Many viewers, one stalled: does anyone but the stalled viewer notice?
//!
//! ```text
//! cargo run --release -p appeal-web --example viewers -- [VIEWERS] [SECONDS] [SPEED]
//! ```
//!
//! Serves the bundled office in this process on 127.0.0.1 (with an access token, so every
//! request goes through the token check) at SPEED × real time (default 20) with a task always
//! queued, then measures twice for SECONDS each (default 10): with no viewer, and with VIEWERS
//! (default 100) WebSocket viewers reading everything plus one stalled viewer that never reads.
//! Reports state frames per second each viewer received (min, median, max), the CPU of the
//! server's threads (`/proc/self/task/*/stat`; 100 % = one core) and of the client threads, the
//! simulation speed (robot seconds per wall second) in both phases and their ratio, and the
//! server's count of dropped frames and stalled viewers. The stalled viewer's frames are dropped
//! once the kernel's socket buffers to it are full (with a 4 MiB send buffer, after some 20 s at
//! 20 Hz), and it is disconnected 10 s later: give SECONDS ≥ 30 to see both. Traffic stays on
//! loopback; the run ends by itself.

use futures_util::StreamExt;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

const TOKEN: &str = "load-test-token-0123456789";

/// utime + stime of a thread's `stat`, in clock ticks, and its name.
fn ticks_of(path: &std::path::Path) -> Option<(String, u64)> {
    let stat = std::fs::read_to_string(path).ok()?;
    let name = stat[stat.find('(')? + 1..stat.rfind(')')?].to_owned();
    let f: Vec<&str> = stat[stat.rfind(')')? + 2..].split_whitespace().collect();
    Some((
        name,
        f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?,
    ))
}

/// CPU ticks of this process's server threads (`appeal-*`) and of all the others.
fn cpu_ticks() -> (u64, u64) {
    let (mut server, mut other) = (0, 0);
    for entry in std::fs::read_dir("/proc/self/task").into_iter().flatten() {
        let Ok(entry) = entry else { continue };
        if let Some((name, t)) = ticks_of(&entry.path().join("stat")) {
            if name.starts_with("appeal-") {
                server += t;
            } else {
                other += t;
            }
        }
    }
    (server, other)
}

fn serve_local(speed: f64, max_viewers: usize) -> SocketAddr {
    use appeal_map::{OfficeParams, generate_office};
    let office = generate_office(&OfficeParams::default()).expect("the bundled office");
    let g0 = office.goals[0].position();
    let start = appeal_core::Pose2::new(g0.x, g0.y, 0.0);
    let mut options = appeal_web::ServeOptions::new(office.grid, office.goals, start);
    options.speed = speed;
    options.sim.world.people.count = 2;
    options.sim.world.boxes.count = 2;
    options.limits.max_viewers = max_viewers;
    options.access.token = Some(TOKEN.into());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("appeal-server".into())
        .spawn(move || {
            appeal_web::serve_blocking(options, "127.0.0.1:0".parse().unwrap(), |a| {
                tx.send(a).unwrap();
            })
            .expect("the server runs");
        })
        .unwrap();
    rx.recv().expect("the server starts")
}

async fn request(addr: SocketAddr, method: &str, path: &str, body: &str) -> serde_json::Value {
    let mut s = TcpStream::connect(addr).await.expect("connect");
    let req = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nAuthorization: Bearer {TOKEN}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).await.expect("write");
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).await.expect("read");
    let at = raw.windows(4).position(|w| w == b"\r\n\r\n").expect("head") + 4;
    serde_json::from_slice(&raw[at..]).unwrap_or(serde_json::Value::Null)
}

/// Keeps a task queued to one of the named goals, so the robot always drives and plans.
async fn keep_busy(addr: SocketAddr, goals: Vec<String>, stop: Arc<AtomicBool>) {
    let mut k = 0;
    while !stop.load(Ordering::Relaxed) {
        let s = request(addr, "GET", "/api/state", "").await;
        if s["tasks"].as_array().map_or(0, Vec::len) < 2 {
            k += 1;
            let body = format!(r#"{{"goal": "{}"}}"#, goals[k % goals.len()]);
            request(addr, "POST", "/api/tasks", &body).await;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
}

/// Over `seconds`: robot seconds per wall second, frames published per second, the CPU of the
/// server and of the other threads (cores), and the wall time.
struct Phase {
    speed: f64,
    published: f64,
    server_cpu: f64,
    client_cpu: f64,
    wall: f64,
}

async fn measure(addr: SocketAddr, seconds: u64) -> Phase {
    let at = |s: serde_json::Value| {
        let t = s["time"].as_f64().expect("state time");
        (t, s["seq"].as_f64().expect("state seq"))
    };
    let (c0, t0) = (cpu_ticks(), Instant::now());
    let (r0, q0) = at(request(addr, "GET", "/api/state", "").await);
    tokio::time::sleep(Duration::from_secs(seconds)).await;
    let (r1, q1) = at(request(addr, "GET", "/api/state", "").await);
    let (c1, wall) = (cpu_ticks(), t0.elapsed().as_secs_f64());
    let ticks = 100.0 * wall; // USER_HZ
    Phase {
        speed: (r1 - r0) / wall,
        published: (q1 - q0) / wall,
        server_cpu: (c1.0 - c0.0) as f64 / ticks,
        client_cpu: (c1.1 - c0.1) as f64 / ticks,
        wall,
    }
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let arg = |i: usize, d: f64| {
        std::env::args()
            .nth(i)
            .map_or(d, |v| v.parse().expect("numbers: VIEWERS SECONDS SPEED"))
    };
    let (viewers, seconds, speed) = (arg(1, 100.0) as usize, arg(2, 10.0) as u64, arg(3, 20.0));
    let addr = serve_local(speed, viewers + 8);
    let info = request(addr, "GET", "/api/map", "").await;
    let goals: Vec<String> = info["goals"]
        .as_array()
        .expect("goals")
        .iter()
        .map(|g| g["name"].as_str().unwrap().to_owned())
        .collect();
    let stop = Arc::new(AtomicBool::new(false));
    tokio::spawn(keep_busy(addr, goals, Arc::clone(&stop)));
    tokio::time::sleep(Duration::from_secs(2)).await;

    let idle = measure(addr, seconds).await;

    let url = format!("ws://{addr}/ws?token={TOKEN}");
    let sock = tokio::net::TcpSocket::new_v4().unwrap();
    sock.set_recv_buffer_size(4096).unwrap();
    let stream = sock.connect(addr).await.expect("connect");
    let (_stalled, _) = tokio_tungstenite::client_async(url.as_str(), stream)
        .await
        .expect("the stalled viewer connects");
    let counts: Arc<Vec<AtomicU64>> = Arc::new((0..viewers).map(|_| AtomicU64::new(0)).collect());
    let bytes = Arc::new(AtomicU64::new(0));
    let mut tasks = Vec::new();
    for i in 0..viewers {
        let (mut ws, _) = tokio_tungstenite::connect_async(url.as_str())
            .await
            .expect("viewer connects");
        let (counts, stop, bytes) = (Arc::clone(&counts), Arc::clone(&stop), Arc::clone(&bytes));
        tasks.push(tokio::spawn(async move {
            while !stop.load(Ordering::Relaxed) {
                let Ok(Some(Ok(msg))) =
                    tokio::time::timeout(Duration::from_millis(500), ws.next()).await
                else {
                    continue;
                };
                if let Ok(t) = msg.to_text()
                    && t.starts_with("{\"type\":\"state\"")
                {
                    counts[i].fetch_add(1, Ordering::Relaxed);
                    bytes.fetch_add(t.len() as u64, Ordering::Relaxed);
                }
            }
        }));
    }
    tokio::time::sleep(Duration::from_secs(1)).await;
    let before: Vec<u64> = counts.iter().map(|c| c.load(Ordering::Relaxed)).collect();
    let busy = measure(addr, seconds).await;
    let mut rates: Vec<f64> = counts
        .iter()
        .zip(&before)
        .map(|(c, b)| (c.load(Ordering::Relaxed) - b) as f64 / busy.wall)
        .collect();
    stop.store(true, Ordering::Relaxed);
    for t in tasks {
        let _ = t.await;
    }
    let stats = request(addr, "GET", "/api/stats", "").await;
    let frames: u64 = counts.iter().map(|c| c.load(Ordering::Relaxed)).sum();
    rates.sort_by(f64::total_cmp);
    let (min, med, max) = (rates[0], rates[rates.len() / 2], rates[rates.len() - 1]);
    println!("asked speed {speed} ×, publish 20 Hz, {seconds} s per phase");
    for (what, p) in [
        ("0 viewers".to_owned(), &idle),
        (format!("{viewers} viewers + 1 stalled"), &busy),
    ] {
        println!(
            "{what}: {:.2} robot s / wall s, {:.1} frames published / s; server CPU {:.0} %, client CPU {:.0} % ({:.1} s)",
            p.speed,
            p.published,
            p.server_cpu * 100.0,
            p.client_cpu * 100.0,
            p.wall
        );
    }
    println!(
        "simulation speed kept: {:.3} (with / without viewers)",
        busy.speed / idle.speed
    );
    println!(
        "state frames per viewer per second: min {min:.1}, median {med:.1}, max {max:.1}; {:.1} KiB per frame",
        bytes.load(Ordering::Relaxed) as f64 / frames.max(1) as f64 / 1024.0
    );
    println!(
        "server: {} frames queued, {} dropped (queue full), {} skipped (viewer task late), {} stalled viewers closed",
        stats["frames_queued"],
        stats["frames_dropped"],
        stats["frames_skipped"],
        stats["stalled_viewers_closed"]
    );
}

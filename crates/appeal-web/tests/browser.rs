//! The page in a real browser: headless Chromium loads it, a click on a free cell of the map adds
//! a navigation task, a click on a wall shows the server's refusal, and the page shows the task
//! done. Screenshots of the running and the finished task are saved for people to look at.
//!
//! Needs Debian's `chromium` (CI installs it). Without it the test prints why and passes, unless
//! `APPEAL_REQUIRE_BROWSER=1` is set (as CI does), when a missing browser is a failure.
//! Screenshots go to `$APPEAL_SCREENSHOT_DIR`, or the test's temporary directory under `target/`.

mod cdp;
mod common;

use appeal_core::{Pose2, Vec2};
use appeal_map::{OccupancyGrid, OfficeParams, generate_office};
use std::path::PathBuf;
use std::time::Duration;

const WIDTH: u32 = 1600;
const HEIGHT: u32 = 1000;

fn screenshot_dir() -> PathBuf {
    std::env::var_os("APPEAL_SCREENSHOT_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("appeal-web-e2e"))
}

/// The centre of a wall cell: the first cell of the middle row that is occupied with occupied
/// neighbours left and right (the outer wall).
fn wall_point(grid: &OccupancyGrid) -> Vec2 {
    let y = grid.height() / 2;
    let occ = |x: usize| !grid.is_free(appeal_map::Cell::new(x, y));
    let x = (1..grid.width() - 1)
        .find(|&x| {
            occ(x - 1)
                && occ(x)
                && occ(x + 1)
                && grid.get(appeal_map::Cell::new(x, y)) == appeal_map::Occupancy::Occupied
        })
        .expect("the office has an outer wall");
    grid.to_world(appeal_map::Cell::new(x, y))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_click_on_the_map_sends_the_robot_and_the_page_shows_it_done() {
    let Some(exe) = cdp::find_chromium() else {
        let msg = "no chromium on the PATH (apt-get install chromium, or set APPEAL_CHROMIUM)";
        if std::env::var_os("APPEAL_REQUIRE_BROWSER").is_some_and(|v| v == "1") {
            panic!("APPEAL_REQUIRE_BROWSER=1 but {msg}");
        }
        eprintln!("skipping the browser test: {msg}");
        return;
    };

    let office = generate_office(&OfficeParams::default()).unwrap();
    let start = office.goals[0].position();
    // A goal 10–18 m away, so that the robot shows a few ApproachPoints on the way.
    let goal = office
        .goals
        .iter()
        .map(|g| g.position())
        .find(|g| (10.0..18.0).contains(&g.distance(start)))
        .unwrap_or(office.goals[1].position());
    let wall = wall_point(&office.grid);
    let mut options = appeal_web::ServeOptions::new(
        office.grid.clone(),
        office.goals.clone(),
        Pose2::new(start.x, start.y, 0.0),
    );
    options.map_name = "generated office".into();
    options.seed = 3;
    options.speed = 10.0;
    options.sim.world.people.count = 2;
    options.sim.world.boxes.count = 2;
    // A cost model for PROJ: the analytic one (a learned model file works the same way).
    options.model = Some(std::sync::Arc::new(appeal_agent::AnalyticModel::default()));
    let server = common::serve(options).await;
    let addr = server.addr();

    let mut b = cdp::Browser::launch(&exe, WIDTH, HEIGHT)
        .await
        .expect("Chromium starts");
    b.open(&server.url(), WIDTH, HEIGHT)
        .await
        .expect("the page opens");
    b.wait_until(
        "!!(window.appeal && window.appeal.ready && window.appeal.state())",
        Duration::from_secs(60),
        "the page to load and receive the first state",
    )
    .await
    .unwrap();
    let title = b.eval("document.title").await.unwrap();
    assert_eq!(title, "APPEAL · deliberation layer");

    // Pick PROJ in the policy menu, so that the run shows the projected alternatives.
    b.eval("(() => { const s = document.getElementById('policy'); s.value = 'proj'; s.dispatchEvent(new Event('change')); return true; })()")
        .await
        .unwrap();
    b.wait_until(
        "window.appeal.state().policy === 'PROJ'",
        Duration::from_secs(30),
        "the policy menu to switch the server to PROJ",
    )
    .await
    .unwrap();

    // Click the free cell of the goal.
    let at = b
        .eval(&format!(
            "window.appeal.worldToClient({}, {})",
            goal.x, goal.y
        ))
        .await
        .unwrap();
    let (cx, cy) = (at["x"].as_f64().unwrap(), at["y"].as_f64().unwrap());
    assert!(
        cx > 0.0 && cy > 0.0 && cx < WIDTH as f64 && cy < HEIGHT as f64,
        "{at}"
    );
    b.click(cx, cy).await.unwrap();
    b.wait_until(
        "!!document.querySelector('#taskRows tr[data-state=running]')",
        Duration::from_secs(60),
        "the page to list the task as running",
    )
    .await
    .unwrap();
    // The task went where the click was (within a screen pixel or two).
    let s = common::state(addr).await;
    let t = &s["tasks"][0];
    let g = Vec2::new(
        t["goal"][0].as_f64().unwrap(),
        t["goal"][1].as_f64().unwrap(),
    );
    assert!(
        g.distance(goal) < 0.15,
        "clicked {goal:?}, the task goes to {g:?}"
    );
    let id = t["id"].as_u64().unwrap();

    // A click on a wall: refused, the refusal shown on the page, the robot keeps its task.
    let at = b
        .eval(&format!(
            "window.appeal.worldToClient({}, {})",
            wall.x, wall.y
        ))
        .await
        .unwrap();
    b.click(at["x"].as_f64().unwrap(), at["y"].as_f64().unwrap())
        .await
        .unwrap();
    b.wait_until(
        "[...document.querySelectorAll('#errors .err')].some(e => e.textContent.includes('goal rejected'))",
        Duration::from_secs(30),
        "the page to show why the wall click was refused",
    )
    .await
    .unwrap();
    let err = b
        .eval("document.querySelector('#errors .err').textContent")
        .await
        .unwrap();
    assert!(err.as_str().unwrap().contains("422"), "{err}");
    let s = common::state(addr).await;
    assert_eq!(s["tasks"][0]["id"], id, "the robot lost its task");
    assert_eq!(s["tasks"].as_array().unwrap().len(), 1);

    // While it runs: the plan tree highlights the running task, the expansion panel lists the
    // candidates and the projected sequence with its predicted time.
    b.wait_until(
        "!!document.querySelector('#planTree .node.running') && document.querySelectorAll('#candRows tr').length === 3 && document.getElementById('projSummary').textContent.includes('Projected sequence')",
        Duration::from_secs(60),
        "the plan tree and the candidates",
    )
    .await
    .unwrap();
    let dir = screenshot_dir();
    let running = dir.join("running.png");
    b.screenshot(&running).await.unwrap();

    b.wait_until(
        "!!document.querySelector('#taskRows tr[data-state=done]')",
        Duration::from_secs(240),
        "the page to show the task done",
    )
    .await
    .unwrap();
    let actual = b
        .eval("document.querySelector('#taskRows tr[data-state=done] td:nth-child(6)').textContent")
        .await
        .unwrap();
    let secs: f64 = actual
        .as_str()
        .unwrap()
        .parse()
        .expect("an actual time in seconds");
    assert!(secs > 5.0, "actual time {secs} s");
    // Let the finished plan arrive, then take the picture.
    b.wait_until(
        "!!document.querySelector('#planMeta') && document.querySelector('#planMeta').textContent.includes('finished')",
        Duration::from_secs(30),
        "the finished plan",
    )
    .await
    .unwrap();
    let pose = b
        .eval("(() => { const s = window.appeal.state(); return {truth: s.truth, estimate: s.estimate, collisions: s.collisions}; })()")
        .await
        .unwrap();
    println!("at the end: {pose}");
    let done = dir.join("done.png");
    b.screenshot(&done).await.unwrap();
    // A close-up of the robot at its goal (scan against the walls, estimate against truth).
    let at = b
        .eval(&format!(
            "window.appeal.worldToClient({}, {})",
            goal.x, goal.y
        ))
        .await
        .unwrap();
    let (gx, gy) = (at["x"].as_f64().unwrap(), at["y"].as_f64().unwrap());
    b.screenshot_clip(
        &dir.join("done-detail.png"),
        (gx - 120.0, gy - 120.0, 240.0, 240.0),
        3.0,
    )
    .await
    .unwrap();
    // The segmentation layer, switched on with a real click on its checkbox.
    let at = b
        .eval("(() => { const r = document.getElementById('showSeg').getBoundingClientRect(); return {x: r.left + r.width / 2, y: r.top + r.height / 2}; })()")
        .await
        .unwrap();
    b.click(at["x"].as_f64().unwrap(), at["y"].as_f64().unwrap())
        .await
        .unwrap();
    b.wait_until(
        "document.getElementById('showSeg').checked",
        Duration::from_secs(10),
        "the segmentation toggle",
    )
    .await
    .unwrap();
    let seg = dir.join("segmentation.png");
    b.screenshot(&seg).await.unwrap();
    println!(
        "screenshots: {}, {} and {}",
        running.display(),
        done.display(),
        seg.display()
    );
    b.close().await;
    server.shutdown().await.unwrap();
}

/// With an access token: the page opened as `/?token=…` keeps the token, takes it out of the
/// address bar and steers; the same page without it (read-only viewing allowed) watches and
/// shows the server's 401 when asked to steer.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_takes_its_token_from_the_url_and_without_it_only_watches() {
    let Some(exe) = cdp::find_chromium() else {
        if std::env::var_os("APPEAL_REQUIRE_BROWSER").is_some_and(|v| v == "1") {
            panic!("APPEAL_REQUIRE_BROWSER=1 but no chromium on the PATH");
        }
        eprintln!("skipping the browser test: no chromium on the PATH");
        return;
    };
    let token = "browser-token-0123456789abcdef";
    let mut options = common::floor_options();
    options.access.token = Some(token.into());
    options.access.public_view = true;
    let server = common::serve(options).await;
    let addr = server.addr();
    let mut b = cdp::Browser::launch(&exe, WIDTH, HEIGHT)
        .await
        .expect("Chromium starts");
    let ready = "!!(window.appeal && window.appeal.ready && window.appeal.state())";
    let wait = Duration::from_secs(60);
    b.open(&format!("{}?token={token}", server.url()), WIDTH, HEIGHT)
        .await
        .expect("the page opens");
    b.wait_until(ready, wait, "the page with its token")
        .await
        .unwrap();
    assert_eq!(b.eval("location.search").await.unwrap(), "");
    let click_pause = "document.getElementById('pause').click(), true";
    b.eval(click_pause).await.unwrap();
    b.wait_until("window.appeal.state().paused === true", wait, "the pause")
        .await
        .unwrap();
    assert_eq!(common::state(addr).await["paused"], true);

    // The same page without the token: it watches, says so, and cannot resume.
    b.eval("sessionStorage.clear(), location.reload(), true")
        .await
        .unwrap();
    b.wait_until(ready, wait, "the page without its token")
        .await
        .unwrap();
    b.wait_until(
        "document.getElementById('connText').textContent.includes('view only')",
        wait,
        "the page to say it only watches",
    )
    .await
    .unwrap();
    b.eval(click_pause).await.unwrap();
    b.wait_until(
        "[...document.querySelectorAll('#errors .err')].some(e => e.textContent.includes('401'))",
        wait,
        "the page to show the server's 401",
    )
    .await
    .unwrap();
    assert_eq!(common::state(addr).await["paused"], true);
    b.close().await;
    server.shutdown().await.unwrap();
}

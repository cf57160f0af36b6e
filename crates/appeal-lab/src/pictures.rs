//! Pictures of missions: the map, the goals, the path driven coloured by the expansion that chose
//! each ApproachPoint, the target points, and — for a chosen decision — the candidates and the
//! projected sequence of ApproachPoints (the paper's Figure 2, right).

use crate::mission::MissionResult;
use crate::scenario::Scenario;
use appeal_agent::domain::ExpansionRecord;
use appeal_agent::{Candidate, Choice};
use appeal_core::Vec2;
use appeal_map::Goal;
use appeal_viz::{Colour, LegendEntry, MapPicture, Stroke, VizError, palette};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The colour of an expansion distance: 1 m blue, 2 m green, 4 m red (others purple).
pub fn expansion_colour(distance: Option<f64>) -> Colour {
    match distance {
        Some(d) if d <= 1.0 => Colour::BLUE,
        Some(d) if d <= 2.0 => Colour::GREEN,
        Some(d) if d <= 4.0 => Colour::RED,
        Some(_) => Colour::PURPLE,
        None => Colour::GREY,
    }
}

fn expansion_legend() -> Vec<LegendEntry> {
    vec![
        LegendEntry::line("path driven, ApproachPoint 1 m ahead", Colour::BLUE),
        LegendEntry::line("… 2 m ahead", Colour::GREEN),
        LegendEntry::line("… 4 m ahead", Colour::RED),
        LegendEntry::dot("target points", Colour::BLACK),
        LegendEntry::dot("goals", Colour::ORANGE),
    ]
}

/// Draws goal points with their names.
pub fn draw_goals(pic: &mut MapPicture, goals: &[Goal]) -> Result<(), VizError> {
    let style = pic.text_style(Colour::BLACK);
    for g in goals {
        pic.disc(g.position(), 0.2, Colour::ORANGE)?;
        pic.label(g.position(), &g.name, &style, (6, -6))?;
    }
    Ok(())
}

/// Draws a mission's true path, coloured by expansion, and its target points.
pub fn draw_mission(pic: &mut MapPicture, result: &MissionResult) -> Result<(), VizError> {
    let traj = &result.trajectory;
    let mut i = 0;
    while i + 1 < traj.len() {
        // One polyline per run of the same expansion.
        let e = traj[i].expansion;
        let mut j = i + 1;
        while j + 1 < traj.len() && traj[j].expansion == e {
            j += 1;
        }
        let pts: Vec<Vec2> = traj[i..=j].iter().map(|p| p.truth.position()).collect();
        pic.polyline(&pts, Stroke::new(expansion_colour(e), 2))?;
        i = j;
    }
    for a in &result.approaches {
        pic.disc(a.target, 0.07, Colour::BLACK)?;
    }
    Ok(())
}

/// What a picture of one MDPgoto decision shows: plain data, so an experiment can keep it in a
/// checkpoint (an [`ExpansionRecord`] holds the planner's whole path index).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub now: std::time::Duration,
    pub pose: appeal_core::Pose2,
    /// The optimal path's points from the pose to the goal.
    pub path: Vec<Vec2>,
    pub candidates: Vec<Candidate>,
    pub chosen: Candidate,
    pub choice: Option<Choice>,
}

impl From<&ExpansionRecord> for Decision {
    fn from(x: &ExpansionRecord) -> Self {
        Decision {
            now: x.now,
            pose: x.pose,
            path: x.path.points().to_vec(),
            candidates: x.candidates.clone(),
            chosen: x.chosen,
            choice: x.choice.clone(),
        }
    }
}

/// Draws one decision: every candidate's target (hollow) and the projected sequence of end
/// points the policy chose (filled, joined), if the policy projected.
pub fn draw_decision(pic: &mut MapPicture, decision: &Decision) -> Result<(), VizError> {
    pic.polyline(&decision.path, Stroke::new(Colour::GREY, 1))?;
    for c in &decision.candidates {
        pic.circle(
            c.target,
            0.2,
            Stroke::new(expansion_colour(Some(c.distance)), 2),
        )?;
    }
    pic.pose(decision.pose, 0.6, Colour::BLACK)?;
    if let Some(p) = decision.choice.as_ref().and_then(|c| c.projection.as_ref()) {
        let mut pts = vec![decision.pose.position()];
        pts.extend(p.waypoints.iter().copied());
        pic.polyline(&pts, Stroke::new(Colour::PURPLE, 2))?;
        for &w in &p.waypoints {
            pic.disc(w, 0.1, Colour::PURPLE)?;
        }
    }
    Ok(())
}

/// The trajectory picture of `appeal run`: map, goals, the true path by expansion, the pose
/// estimate, targets, and — for a projecting policy — one decision with its candidates and the
/// projected sequence of ApproachPoints (the first where it chose other than the default).
pub fn save_mission_picture(
    scenario: &Scenario,
    result: &MissionResult,
    title: &str,
    path: &Path,
) -> Result<(), VizError> {
    let mut pic = MapPicture::occupancy(&scenario.grid)?;
    let estimate: Vec<Vec2> = result
        .trajectory
        .iter()
        .map(|p| p.estimate.position())
        .collect();
    if estimate.len() > 1 {
        pic.polyline(&estimate, Stroke::new(Colour::GREY, 1))?;
    }
    draw_mission(&mut pic, result)?;
    let default_index = scenario.world.config().default_index();
    let projected =
        |x: &&ExpansionRecord| x.choice.as_ref().is_some_and(|c| c.projection.is_some());
    let decision = result
        .expansions
        .iter()
        .filter(projected)
        .find(|x| x.chosen.index != default_index)
        .or_else(|| result.expansions.iter().find(projected));
    let mut legend = expansion_legend();
    legend.push(LegendEntry::line("pose estimate", Colour::GREY));
    if let Some(d) = decision {
        draw_decision(&mut pic, &Decision::from(d))?;
        legend.push(LegendEntry::line(
            format!(
                "projection at t = {:.1} s: ApproachPoint end points",
                d.now.as_secs_f64()
            ),
            Colour::PURPLE,
        ));
    }
    draw_goals(&mut pic, &scenario.goals)?;
    pic.title(title)?;
    pic.legend_in_emptiest_corner(&legend, &[Colour::WHITE, palette::UNKNOWN])?;
    save_png(&pic, path)
}

/// Metres of map shown around a failed task's trajectory in its picture.
const FAILURE_MARGIN: f64 = 4.0;

/// The part of `grid` within `margin` of the points (the whole grid when they span it), so a
/// failure on a 100 m building is drawn at a scale where its corridor can be seen.
fn crop_around(
    grid: &appeal_map::OccupancyGrid,
    points: &[Vec2],
    margin: f64,
) -> appeal_map::OccupancyGrid {
    let geo = *grid.geometry();
    let (mut lo, mut hi) = (
        Vec2::new(f64::INFINITY, f64::INFINITY),
        Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for &p in points {
        let g = geo.world_to_grid(p);
        lo = Vec2::new(lo.x.min(g.x), lo.y.min(g.y));
        hi = Vec2::new(hi.x.max(g.x), hi.y.max(g.y));
    }
    if !(lo.x.is_finite() && hi.x.is_finite()) {
        return grid.clone();
    }
    let cell = |v: f64, n: usize| ((v / geo.resolution).floor().max(0.0) as usize).min(n);
    let (x0, y0) = (
        cell(lo.x - margin, geo.width),
        cell(lo.y - margin, geo.height),
    );
    let (x1, y1) = (
        cell(hi.x + margin, geo.width - 1) + 1,
        cell(hi.y + margin, geo.height - 1) + 1,
    );
    if x1 <= x0 || y1 <= y0 {
        return grid.clone();
    }
    let corner = geo.grid_to_world(Vec2::new(
        x0 as f64 * geo.resolution,
        y0 as f64 * geo.resolution,
    ));
    let sub = appeal_map::GridGeometry {
        width: x1 - x0,
        height: y1 - y0,
        resolution: geo.resolution,
        origin: appeal_core::Pose2::new(corner.x, corner.y, geo.origin.theta),
    };
    let mut data = Vec::with_capacity(sub.len());
    for y in y0..y1 {
        for x in x0..x1 {
            data.push(grid.value(appeal_map::Cell::new(x, y)));
        }
    }
    appeal_map::OccupancyGrid::from_ros(sub, data).unwrap_or_else(|| grid.clone())
}

/// The picture of one failed task: the map around it, its goal, the true path (blue) and the
/// pose estimate (grey) from the task's start to where it gave up, and the end pose.
pub fn save_failure_picture(
    grid: &appeal_map::OccupancyGrid,
    segment: &[crate::mission::TrajectoryPoint],
    goal: Vec2,
    title: &str,
    path: &Path,
) -> Result<(), VizError> {
    let truth: Vec<Vec2> = segment.iter().map(|p| p.truth.position()).collect();
    let estimate: Vec<Vec2> = segment.iter().map(|p| p.estimate.position()).collect();
    // Around where the robot drove, not out to a goal it may never have come near: the picture
    // is for seeing why it gave up.
    let shown = crop_around(grid, &truth, FAILURE_MARGIN);
    let mut pic = MapPicture::occupancy(&shown)?;
    if estimate.len() > 1 {
        pic.polyline(&estimate, Stroke::new(Colour::GREY, 1))?;
    }
    if truth.len() > 1 {
        pic.polyline(&truth, Stroke::new(Colour::BLUE, 2))?;
    }
    if let (Some(first), Some(last)) = (segment.first(), segment.last()) {
        pic.pose(first.truth, 0.5, Colour::GREEN)?;
        pic.pose(last.truth, 0.5, Colour::RED)?;
        pic.pose(last.estimate, 0.5, Colour::GREY)?;
    }
    if shown.to_cell(goal).is_some() {
        pic.disc(goal, 0.2, Colour::ORANGE)?;
    }
    pic.title(title)?;
    let legend = [
        LegendEntry::line("true path", Colour::BLUE),
        LegendEntry::line("pose estimate", Colour::GREY),
        LegendEntry::dot("start", Colour::GREEN),
        LegendEntry::dot("end (truth)", Colour::RED),
        LegendEntry::dot("goal", Colour::ORANGE),
    ];
    pic.legend_in_emptiest_corner(&legend, &[Colour::WHITE, palette::UNKNOWN])?;
    save_png(&pic, path)
}

/// Writes a picture atomically (see [`crate::atomic`]).
fn save_png(pic: &MapPicture, path: &Path) -> Result<(), VizError> {
    crate::atomic::write_atomic(path, pic.png_bytes()?).map_err(|e| VizError::write(path, e))
}

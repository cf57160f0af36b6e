//! Writing a recording, one control step at a time.
//!
//! The recorder only reads what the run loop shows it, so a recorded run is the same run; an
//! error while writing is kept and returned by [`Recorder::finish`] instead of stopping the robot
//! mid-task.

use crate::meta::{CELLS_ATTACHMENT, MODEL_ATTACHMENT, RUN_ATTACHMENT};
use crate::{Decision, RecordError, RecordedRun, TRUTH_FRAME, topics};
use appeal_agent::{ExecEvent, StepView};
use appeal_core::{Pose2, Vec2};
use appeal_ros::convert::{self as cv, BASE_FRAME, MAP_FRAME, ODOM_FRAME};
use appeal_ros::geometry_msgs::{Point, PoseStamped, Twist, Vector3};
use appeal_ros::nav_msgs::{OccupancyGrid, Odometry, Path as RosPath};
use appeal_ros::sensor_msgs::LaserScan;
use appeal_ros::std_msgs::ColorRGBA;
use appeal_ros::tf2_msgs::TFMessage;
use appeal_ros::visualization_msgs::{Marker, MarkerArray};
use appeal_ros::{RosMessage, builtin_interfaces::Time};
use mcap::records::MessageHeader;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What to record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordOptions {
    /// Record every n-th laser scan (1: each control step).
    pub scan_every: u32,
    /// Overwrite an existing file.
    pub force: bool,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            scan_every: 1,
            force: false,
        }
    }
}

/// Channel ids.
struct Channels {
    scan: u16,
    odom: u16,
    cmd_vel: u16,
    tf: u16,
    map: u16,
    plan: u16,
    target: u16,
    alternatives: u16,
    decisions: u16,
    approach_points: u16,
    tasks: u16,
    plan_trees: u16,
}

/// Writes one run to an MCAP file.
pub struct Recorder {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    ch: Channels,
    options: RecordOptions,
    sequence: u32,
    steps: u64,
    task: u64,
    error: Option<RecordError>,
}

/// QoS of a latched topic, as rosbag2 writes it, so `ros2 bag play` re-latches `/map`.
const LATCHED_QOS: &str = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n  \
deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    \
nsec: 4294967295\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    \
nsec: 4294967295\n  avoid_ros_namespace_conventions: false\n";

#[derive(Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
enum TaskEvent<'a> {
    Started { id: u64, name: &'a str, goal: Vec2 },
    Finished(&'a appeal_agent::TaskReport),
}

#[derive(Serialize)]
struct PlanTree<'a> {
    task: u64,
    tree: &'a str,
}

impl Recorder {
    /// Creates `path` (refusing an existing file unless `options.force`) and writes the map and
    /// what replay needs.
    pub fn create(
        path: &Path,
        run: &RecordedRun,
        options: RecordOptions,
    ) -> Result<Self, RecordError> {
        let io = |e: std::io::Error| RecordError::Io {
            path: path.to_owned(),
            message: e.to_string(),
        };
        let file = if options.force {
            File::create(path)
        } else {
            File::create_new(path)
        }
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => RecordError::Exists {
                path: path.to_owned(),
            },
            _ => io(e),
        })?;
        let mc = |e: mcap::McapError| RecordError::Mcap {
            path: path.to_owned(),
            message: e.to_string(),
        };
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .create(BufWriter::new(file))
            .map_err(mc)?;
        let ch = Channels::add(&mut writer).map_err(mc)?;
        let mut rec = Recorder {
            path: path.to_owned(),
            writer,
            ch,
            options: RecordOptions {
                scan_every: options.scan_every.max(1),
                ..options
            },
            sequence: 0,
            steps: 0,
            task: 0,
            error: None,
        };
        rec.write_run(run)?;
        Ok(rec)
    }

    fn write_run(&mut self, run: &RecordedRun) -> Result<(), RecordError> {
        let t0 = Time::default();
        let grid = cv::occupancy_grid_msg(&run.grid, cv::header(t0, MAP_FRAME), t0)?;
        self.ros(self.ch.map, Duration::ZERO, &grid)?;
        let doc = serde_json::to_vec_pretty(&run.doc()).expect("plain data serializes");
        let cells = run.cells().map_err(|e| self.io(e))?;
        self.attach(RUN_ATTACHMENT, "application/json", doc)?;
        self.attach(CELLS_ATTACHMENT, "application/zstd", cells)?;
        if let Some(model) = &run.model {
            self.attach(
                MODEL_ATTACHMENT,
                "application/json",
                model.clone().into_bytes(),
            )?;
        }
        let meta = BTreeMap::from([
            (
                "recorded_by".to_owned(),
                run.run.source.command().to_owned(),
            ),
            ("seed".to_owned(), run.run.seed.to_string()),
            ("policy".to_owned(), run.run.policy.clone()),
            ("command".to_owned(), run.run.command.join(" ")),
        ]);
        self.writer
            .write_metadata(&mcap::records::Metadata {
                name: "appeal".to_owned(),
                metadata: meta,
            })
            .map_err(|e| self.mcap(e))
    }

    fn attach(&mut self, name: &str, media: &str, data: Vec<u8>) -> Result<(), RecordError> {
        let attachment = mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: name.to_owned(),
            media_type: media.to_owned(),
            data: data.into(),
        };
        self.writer.attach(&attachment).map_err(|e| self.mcap(e))
    }

    fn io(&self, e: std::io::Error) -> RecordError {
        RecordError::Io {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn mcap(&self, e: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn raw(&mut self, channel: u16, t: Duration, data: &[u8]) -> Result<(), RecordError> {
        let ns = u64::try_from(t.as_nanos()).unwrap_or(u64::MAX);
        self.sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| self.mcap(e))
    }

    fn ros<M: RosMessage>(&mut self, ch: u16, t: Duration, msg: &M) -> Result<(), RecordError> {
        let bytes = appeal_ros::encode(msg)?;
        self.raw(ch, t, &bytes)
    }

    fn json<T: Serialize>(&mut self, ch: u16, t: Duration, value: &T) -> Result<(), RecordError> {
        let bytes = serde_json::to_vec(value).expect("plain data serializes");
        self.raw(ch, t, &bytes)
    }

    /// Records one control step; `truth` is the simulator's true pose (`None` on a real robot).
    pub fn step(&mut self, truth: Option<Pose2>, view: &StepView<'_>) {
        if self.error.is_none()
            && let Err(e) = self.try_step(truth, view)
        {
            self.error = Some(e);
        }
    }

    fn try_step(&mut self, truth: Option<Pose2>, view: &StepView<'_>) -> Result<(), RecordError> {
        let obs = view.observation;
        let t = obs.stamp;
        let stamp = cv::time_from_duration(t)?;
        if self
            .steps
            .is_multiple_of(u64::from(self.options.scan_every))
        {
            let scan = cv::laser_scan_msg(&obs.scan, cv::header(stamp, BASE_FRAME));
            self.ros(self.ch.scan, t, &scan)?;
        }
        self.steps += 1;
        let odom = cv::odometry_msg(
            cv::header(stamp, ODOM_FRAME),
            BASE_FRAME,
            obs.odometry,
            obs.velocity,
        );
        self.ros(self.ch.odom, t, &odom)?;
        self.ros(self.ch.cmd_vel, t, &cv::twist_msg(view.command))?;
        let inverse_odom = Pose2::new(0.0, 0.0, 0.0).relative_to(obs.odometry);
        let mut tf = cv::tf_message(stamp, view.estimate.compose(inverse_odom), obs.odometry);
        if let Some(truth) = truth {
            tf.transforms.push(cv::transform_stamped(
                cv::header(stamp, MAP_FRAME),
                TRUTH_FRAME,
                truth,
            ));
        }
        self.ros(self.ch.tf, t, &tf)?;
        for e in view.events {
            self.event(t, stamp, e)?;
        }
        Ok(())
    }

    fn event(&mut self, t: Duration, stamp: Time, e: &ExecEvent) -> Result<(), RecordError> {
        match e {
            ExecEvent::TaskStarted { id, name, goal } => {
                self.task = *id;
                let ev = TaskEvent::Started {
                    id: *id,
                    name,
                    goal: *goal,
                };
                self.json(self.ch.tasks, t, &ev)
            }
            ExecEvent::TaskFinished(r) => self.json(self.ch.tasks, t, &TaskEvent::Finished(r)),
            ExecEvent::ApproachFinished(a) => self.json(self.ch.approach_points, t, a),
            ExecEvent::PlanFinished(p) => {
                let tree = p.render();
                let doc = PlanTree {
                    task: self.task,
                    tree: &tree,
                };
                self.json(self.ch.plan_trees, t, &doc)
            }
            ExecEvent::Expanded(x) => {
                let header = cv::header(stamp, MAP_FRAME);
                let path = cv::path_msg(header.clone(), x.path.points());
                self.ros(self.ch.plan, t, &path)?;
                let heading = (x.chosen.target - x.pose.position()).angle();
                let target = PoseStamped {
                    header: header.clone(),
                    pose: cv::pose_msg(Pose2::new(x.chosen.target.x, x.chosen.target.y, heading)),
                };
                self.ros(self.ch.target, t, &target)?;
                self.ros(self.ch.alternatives, t, &alternatives(header, x))?;
                self.json(self.ch.decisions, t, &Decision::new(self.task, x))
            }
            ExecEvent::Replanned(_) => Ok(()),
        }
    }

    /// Writes the summary section and closes the file.
    pub fn finish(mut self) -> Result<PathBuf, RecordError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.writer.finish().map_err(|e| self.mcap(e))?;
        Ok(self.path)
    }
}

fn point(p: Vec2) -> Point {
    Point {
        x: p.x,
        y: p.y,
        z: 0.0,
    }
}

const CHOSEN: ColorRGBA = ColorRGBA {
    r: 0.1,
    g: 0.8,
    b: 0.2,
    a: 1.0,
};
const OTHER: ColorRGBA = ColorRGBA {
    r: 0.6,
    g: 0.6,
    b: 0.6,
    a: 0.8,
};

/// The candidates of an expansion (the chosen one green) and the projected sequence.
fn alternatives(
    header: appeal_ros::std_msgs::Header,
    x: &appeal_agent::domain::ExpansionRecord,
) -> MarkerArray {
    let base = Marker {
        header,
        pose: cv::pose_msg(Pose2::new(0.0, 0.0, 0.0)),
        ..Marker::default()
    };
    let mut markers = vec![Marker {
        action: Marker::DELETEALL,
        ..base.clone()
    }];
    markers.push(Marker {
        ns: "candidates".to_owned(),
        r#type: Marker::SPHERE_LIST,
        scale: Vector3 {
            x: 0.25,
            y: 0.25,
            z: 0.25,
        },
        color: OTHER,
        points: x.candidates.iter().map(|c| point(c.target)).collect(),
        colors: x
            .candidates
            .iter()
            .map(|c| {
                if c.index == x.chosen.index {
                    CHOSEN
                } else {
                    OTHER
                }
            })
            .collect(),
        ..base.clone()
    });
    if let Some(p) = x.choice.as_ref().and_then(|c| c.projection.as_ref()) {
        let mut points = vec![point(x.pose.position())];
        points.extend(p.waypoints.iter().map(|&w| point(w)));
        markers.push(Marker {
            ns: "projection".to_owned(),
            id: 1,
            r#type: Marker::LINE_STRIP,
            scale: Vector3 {
                x: 0.05,
                ..Vector3::default()
            },
            color: ColorRGBA {
                r: 0.9,
                g: 0.5,
                b: 0.1,
                a: 1.0,
            },
            points,
            ..base
        });
    }
    MarkerArray { markers }
}

impl Channels {
    fn add(w: &mut mcap::Writer<BufWriter<File>>) -> mcap::McapResult<Self> {
        let none = BTreeMap::new();
        let mut ros = |topic: &str, name: &str, def: String, meta: &BTreeMap<String, String>| {
            let schema = w.add_schema(name, "ros2msg", def.as_bytes())?;
            w.add_channel(schema, topic, "cdr", meta)
        };
        let latched = BTreeMap::from([("offered_qos_profiles".to_owned(), LATCHED_QOS.to_owned())]);
        let scan = ros(
            topics::SCAN,
            LaserScan::TYPE_NAME,
            LaserScan::definition(),
            &none,
        )?;
        let odom = ros(
            topics::ODOM,
            Odometry::TYPE_NAME,
            Odometry::definition(),
            &none,
        )?;
        let cmd_vel = ros(
            topics::CMD_VEL,
            Twist::TYPE_NAME,
            Twist::definition(),
            &none,
        )?;
        let tf = ros(
            topics::TF,
            TFMessage::TYPE_NAME,
            TFMessage::definition(),
            &none,
        )?;
        let map = ros(
            topics::MAP,
            OccupancyGrid::TYPE_NAME,
            OccupancyGrid::definition(),
            &latched,
        )?;
        let plan = ros(
            topics::PLAN,
            RosPath::TYPE_NAME,
            RosPath::definition(),
            &none,
        )?;
        let target = ros(
            topics::TARGET,
            PoseStamped::TYPE_NAME,
            PoseStamped::definition(),
            &none,
        )?;
        let alternatives = ros(
            topics::ALTERNATIVES,
            MarkerArray::TYPE_NAME,
            MarkerArray::definition(),
            &none,
        )?;
        // Schemaless JSON (schema id 0, which the MCAP spec allows for `json`): rosbags 0.11.9
        // refuses a whole file whose schemas include a `jsonschema` one. The type is in metadata.
        let mut json = |topic: &str, title: &str, description: &str| {
            let meta = BTreeMap::from([
                ("appeal_type".to_owned(), title.to_owned()),
                ("description".to_owned(), description.to_owned()),
            ]);
            w.add_channel(0, topic, "json", &meta)
        };
        Ok(Channels {
            scan,
            odom,
            cmd_vel,
            tf,
            map,
            plan,
            target,
            alternatives,
            decisions: json(
                topics::DECISIONS,
                "appeal.Decision",
                "An MDPgoto expansion: the ApproachPoint chosen, its candidates, the projection",
            )?,
            approach_points: json(
                topics::APPROACH_POINTS,
                "appeal.ApproachRecord",
                "One executed ApproachPoint (the execution log, as approach_points.jsonl)",
            )?,
            tasks: json(
                topics::TASKS,
                "appeal.TaskEvent",
                "A navigation task started or finished (with its report)",
            )?,
            plan_trees: json(
                topics::PLAN_TREES,
                "appeal.PlanTree",
                "The HTN plan tree of a task as it stood when the task ended",
            )?,
        })
    }
}

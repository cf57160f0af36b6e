#!/usr/bin/env python3
"""ir-sim (PyPI `ir-sim`, an independent Python robot simulator) as a ROS 2-style robot on zenoh.

A second simulator appeal did not write, behind the same wire as `appeal robot serve`: topics
`clock`, `scan`, `odom`, `tf` (ROS 2 CDR, encoded by rosbags), commands on `cmd_vel`, keys in
zenoh-bridge-ros2dds format (`NAMESPACE/topic`). So `appeal run --robot zenoh --lockstep` and
`appeal experiment` with an `[evaluate.robot]` drive it unchanged.

The robot (what ir-sim simulates, not appeal):
  * a differential drive with a circular footprint of --radius, ir-sim's `diff` kinematics with
    velocity limits --v-max/--omega-max-deg and acceleration limits --accel/--angular-accel-deg
    (appeal's RobotLimits and SimConfig robot section), ir-sim's velocity noise on
    (`noise: true`, alpha [a², 0, 0, a²] with a = --actuation: the achieved velocity has σ = a·|v|);
  * ir-sim's lidar2d: --beams beams over --fov-deg, range --range-max, its Gaussian range
    noise on with std --laser-std (ir-sim's default 0.2 m is far noisier than a SICK LMS);
  * the map's occupied cells (map_server thresholds of the YAML) as ir-sim's obstacle map;
    unknown cells are free, as appeal's own simulator treats them;
  * odometry: ir-sim gives the true pose only, so this driver adds encoder-like drift, seeded:
    appeal's random-walk α1–α4 model (heading variance α1 per rad turned + α2 per m driven,
    distance variance α3 per m driven + α4 per rad turned), on the motion ir-sim made.

Pacing, as `appeal robot serve`:
  * --lockstep: publish the state at t, republish every --republish s until a cmd_vel arrives,
    then advance ir-sim one step of --period and publish t + period. Time stands still without
    commands; same --seed, same commands → the same run, bit for bit.
  * otherwise real time (× --speed) with the latest command, and a watchdog: no cmd_vel for
    --watchdog wall seconds → the robot is commanded to stop.
Malformed or non-finite cmd_vel messages are counted and ignored. On exit (--limit reached,
SIGTERM, Ctrl-C, stdin closed with --exit-on-eof) the robot is stopped. Prints one JSON line with
what it did on stderr when it ends.

Usage: irsim_robot.py --map MAP.yaml --start X,Y,THETA [--seed N] [--listen tcp/127.0.0.1:7447]
       [--namespace NS] [--lockstep] ...   (--help for all)
"""

import argparse
import json
import math
import os
import queue
import signal
import sys
import tempfile
import threading
import time

os.environ.setdefault('MPLBACKEND', 'Agg')  # headless: ir-sim imports matplotlib
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402


def die(msg):
    print(f'irsim_robot: {msg}', file=sys.stderr)
    sys.exit(2)


def load_map(path):
    """A map_server YAML + image as (occupied[row from top, col], resolution, origin x, y)."""
    import yaml
    from PIL import Image
    try:
        with open(path) as f:
            meta = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        die(f'cannot read map {path}: {e}')
    if not isinstance(meta, dict):
        die(f'{path}: not a map_server YAML mapping')
    for field in ('image', 'resolution', 'origin'):
        if field not in meta:
            die(f'{path}: field `{field}` is missing')
    res = float(meta['resolution'])
    if not (math.isfinite(res) and res > 0):
        die(f'{path}: field `resolution` must be a positive number, got {meta["resolution"]}')
    origin = meta['origin']
    if not (isinstance(origin, list) and len(origin) == 3):
        die(f'{path}: field `origin` must be [x, y, yaw]')
    if abs(float(origin[2])) > 1e-9:
        die(f'{path}: field `origin` has yaw {origin[2]}; ir-sim maps are axis-aligned (yaw 0)')
    image = os.path.join(os.path.dirname(os.path.abspath(path)), str(meta['image']))
    try:
        img = np.asarray(Image.open(image).convert('L'), dtype=np.float64)
    except OSError as e:
        die(f'{path}: field `image`: cannot read {image}: {e}')
    negate = int(meta.get('negate', 0))
    occ_t = float(meta.get('occupied_thresh', 0.65))
    # map_server: p = (255 - v) / 255 (or v / 255 negated); occupied when p > occupied_thresh.
    p = img / 255.0 if negate else (255.0 - img) / 255.0
    return p > occ_t, res, float(origin[0]), float(origin[1])


def irsim_world(args, tmp):
    """The ir-sim world file (and its obstacle image) for the map and robot."""
    occupied, res, ox, oy = load_map(args.map)
    rows, cols = occupied.shape
    from PIL import Image
    png = os.path.join(tmp, 'obstacles.png')
    # ir-sim's image convention: black = obstacle, row 0 = the top (largest y), as map_server's.
    Image.fromarray(np.where(occupied, 0, 255).astype(np.uint8)).save(png)
    x, y, th = args.start
    a2 = args.actuation ** 2
    world = {
        'world': {
            'width': cols * res, 'height': rows * res, 'offset': [ox, oy],
            'step_time': args.period, 'sample_time': args.period,
            'collision_mode': 'stop', 'control_mode': 'auto', 'obstacle_map': png,
        },
        'robot': [{
            'kinematics': {'name': 'diff', 'noise': args.actuation > 0,
                           'alpha': [a2, 0.0, 0.0, a2]},
            'shape': {'name': 'circle', 'radius': args.radius},
            'state': [x, y, th],
            'goal': [x, y, th],
            'vel_max': [args.v_max, math.radians(args.omega_max_deg)],
            'vel_min': [-args.v_max, -math.radians(args.omega_max_deg)],
            'acce': [args.accel, math.radians(args.angular_accel_deg)],
            'sensors': [{
                'name': 'lidar2d', 'range_min': 0.0, 'range_max': args.range_max,
                'angle_range': math.radians(args.fov_deg), 'number': args.beams,
                'noise': args.laser_std > 0, 'std': args.laser_std, 'angle_std': 0.0,
            }],
        }],
    }
    path = os.path.join(tmp, 'world.yaml')
    import yaml
    with open(path, 'w') as f:
        yaml.safe_dump(world, f)
    return path


class Odometry:
    """Wheel odometry on the motion ir-sim made: appeal's random-walk α1–α4 drift, seeded."""

    def __init__(self, pose, alphas, seed):
        self.pose = np.array(pose, dtype=float)  # the odom frame starts at the true start pose
        self.prev = np.array(pose, dtype=float)
        self.alphas = alphas
        self.rng = np.random.default_rng([seed, 0x0D0])

    def update(self, true_pose):
        a1, a2, a3, a4 = self.alphas
        dx, dy = true_pose[0] - self.prev[0], true_pose[1] - self.prev[1]
        dth = math.remainder(true_pose[2] - self.prev[2], math.tau)
        # Signed distance along the mean heading of the step (backwards is negative).
        mid = self.prev[2] + dth / 2
        d = dx * math.cos(mid) + dy * math.sin(mid)
        turn, dist = abs(dth), abs(d)
        d += self.rng.normal(0.0, math.sqrt(a3 * dist + a4 * turn))
        dth += self.rng.normal(0.0, math.sqrt(a1 * turn + a2 * dist))
        h = self.pose[2] + dth / 2
        self.pose[0] += d * math.cos(h)
        self.pose[1] += d * math.sin(h)
        self.pose[2] = math.remainder(self.pose[2] + dth, math.tau)
        self.prev = np.array(true_pose, dtype=float)


class Wire:
    """The ROS 2 messages of one step, CDR-encoded by rosbags (Jazzy), as appeal's wire.rs."""

    def __init__(self):
        from rosbags.typesys import Stores, get_typestore
        self.ts = get_typestore(Stores.ROS2_JAZZY)
        t = self.ts.types
        self.T = {k: t[v] for k, v in {
            'Time': 'builtin_interfaces/msg/Time', 'Header': 'std_msgs/msg/Header',
            'Clock': 'rosgraph_msgs/msg/Clock', 'Scan': 'sensor_msgs/msg/LaserScan',
            'Odom': 'nav_msgs/msg/Odometry', 'PoseCov': 'geometry_msgs/msg/PoseWithCovariance',
            'TwistCov': 'geometry_msgs/msg/TwistWithCovariance', 'Pose': 'geometry_msgs/msg/Pose',
            'Point': 'geometry_msgs/msg/Point', 'Quat': 'geometry_msgs/msg/Quaternion',
            'Twist': 'geometry_msgs/msg/Twist', 'Vec': 'geometry_msgs/msg/Vector3',
            'TF': 'tf2_msgs/msg/TFMessage', 'TfS': 'geometry_msgs/msg/TransformStamped',
            'Transform': 'geometry_msgs/msg/Transform'}.items()}

    def enc(self, msg, name):
        return bytes(self.ts.serialize_cdr(msg, name))

    def twist(self, raw):
        m = self.ts.deserialize_cdr(raw, 'geometry_msgs/msg/Twist')
        return float(m.linear.x), float(m.angular.z)

    def state(self, t_ns, scan, odom_pose, vel):
        T = self.T
        stamp = T['Time'](sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
        hdr = lambda frame: T['Header'](stamp=stamp, frame_id=frame)  # noqa: E731
        n = len(scan['ranges'])
        ranges = np.where(scan['valid'], scan['ranges'], np.inf).astype(np.float32)
        rmax = np.float32(scan['range_max'])
        # appeal's convention (REP 117): a hit is strictly below range_max, no return is +inf.
        ranges = np.where(np.isfinite(ranges), np.minimum(ranges, np.nextafter(rmax, 0)), ranges)
        amin = float(scan['angle_min'])
        inc = float(scan['angle_increment'])
        msg_scan = T['Scan'](
            header=hdr('base_link'), angle_min=amin, angle_max=amin + (n - 1) * inc,
            angle_increment=inc, time_increment=0.0, scan_time=0.0, range_min=0.0,
            range_max=float(rmax), ranges=ranges, intensities=np.zeros(0, dtype=np.float32))
        x, y, th = (float(v) for v in odom_pose)
        q = T['Quat'](x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2))
        pose = T['Pose'](position=T['Point'](x=x, y=y, z=0.0), orientation=q)
        twist = T['Twist'](linear=T['Vec'](x=float(vel[0]), y=0.0, z=0.0),
                           angular=T['Vec'](x=0.0, y=0.0, z=float(vel[1])))
        zero = np.zeros(36, dtype=np.float64)
        odom = T['Odom'](header=hdr('odom'), child_frame_id='base_link',
                         pose=T['PoseCov'](pose=pose, covariance=zero),
                         twist=T['TwistCov'](twist=twist, covariance=zero))
        tf = T['TF'](transforms=[T['TfS'](
            header=hdr('odom'), child_frame_id='base_link',
            transform=T['Transform'](translation=T['Vec'](x=x, y=y, z=0.0), rotation=q))])
        clock = T['Clock'](clock=stamp)
        return [('clock', self.enc(clock, 'rosgraph_msgs/msg/Clock')),
                ('scan', self.enc(msg_scan, 'sensor_msgs/msg/LaserScan')),
                ('odom', self.enc(odom, 'nav_msgs/msg/Odometry')),
                ('tf', self.enc(tf, 'tf2_msgs/msg/TFMessage'))]


def parse_args():
    def triple(s):
        try:
            v = [float(p) for p in s.split(',')]
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected X,Y,THETA, got {s!r}')
        if len(v) != 3 or not all(math.isfinite(p) for p in v):
            raise argparse.ArgumentTypeError(f'expected three finite numbers X,Y,THETA, got {s!r}')
        return v

    def positive(s):
        v = float(s)
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f'must be a positive number, got {s}')
        return v

    def nonneg(s):
        v = float(s)
        if not (math.isfinite(v) and v >= 0):
            raise argparse.ArgumentTypeError(f'must be a non-negative number, got {s}')
        return v

    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--map', required=True, help='map_server YAML (PGM or PNG image)')
    p.add_argument('--start', required=True, type=triple, help='start pose X,Y,THETA (map frame)')
    p.add_argument('--seed', type=int, default=0, help='seed of every noise (ir-sim and odometry)')
    p.add_argument('--listen', default='tcp/127.0.0.1:7447', help='zenoh endpoint to listen on')
    p.add_argument('--connect', default=None, help='zenoh endpoint to connect to instead')
    p.add_argument('--namespace', default='', help='key prefix (zenoh-bridge-ros2dds namespace)')
    p.add_argument('--lockstep', action='store_true', help='one --period step per cmd_vel')
    p.add_argument('--speed', type=positive, default=1.0, help='robot s per wall s (real time)')
    p.add_argument('--period', type=positive, default=0.1, help='robot seconds per step')
    p.add_argument('--republish', type=positive, default=0.2, help='lock-step republish, wall s')
    p.add_argument('--watchdog', type=positive, default=0.5, help='real time: stop after, wall s')
    p.add_argument('--limit', type=positive, default=None, help='stop after this robot time, s')
    p.add_argument('--exit-on-eof', action='store_true', help='stop when stdin closes')
    p.add_argument('--radius', type=positive, default=0.25)
    p.add_argument('--v-max', type=positive, default=0.75)
    p.add_argument('--omega-max-deg', type=positive, default=100.0)
    p.add_argument('--accel', type=positive, default=0.5)
    p.add_argument('--angular-accel-deg', type=positive, default=100.0)
    p.add_argument('--beams', type=int, default=181)
    p.add_argument('--fov-deg', type=positive, default=180.0)
    p.add_argument('--range-max', type=positive, default=8.0)
    p.add_argument('--laser-std', type=nonneg, default=0.01, help='ir-sim lidar range noise σ, m')
    p.add_argument('--actuation', type=nonneg, default=0.02, help='relative σ of the velocity')
    p.add_argument('--odom-alpha', type=nonneg, nargs=4, default=[4e-4, 1e-4, 1e-4, 1e-6],
                   metavar=('A1', 'A2', 'A3', 'A4'), help="odometry drift, appeal's α1–α4")
    a = p.parse_args()
    if a.beams < 2:
        p.error('--beams must be at least 2')
    return a


def main():
    args = parse_args()
    import irsim
    import zenoh

    tmp = tempfile.mkdtemp(prefix='irsim_robot_')
    env = irsim.make(irsim_world(args, tmp), headless=True, log_level='ERROR', seed=args.seed)
    robot = env.robot
    odom = Odometry(args.start, args.odom_alpha, args.seed)
    wire = Wire()
    period_ns = round(args.period * 1e9)

    conf = zenoh.Config()
    conf.insert_json5('mode', '"peer"')
    if args.connect:
        conf.insert_json5('connect/endpoints', json.dumps([args.connect]))
        conf.insert_json5('listen/endpoints', '[]')
    else:
        conf.insert_json5('listen/endpoints', json.dumps([args.listen]))
    conf.insert_json5('scouting/multicast/enabled', 'false')
    prefix = f'{args.namespace.strip("/")}/' if args.namespace.strip('/') else ''

    stop = threading.Event()
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, lambda *_: stop.set())
    if args.exit_on_eof:
        def watch_stdin():
            sys.stdin.read()
            stop.set()
        threading.Thread(target=watch_stdin, daemon=True).start()

    commands = queue.Queue()
    report = {'steps': 0, 'commands': 0, 'rejected': 0, 'watchdog_stops': 0, 'collisions': 0}
    step = 0
    cmd = (0.0, 0.0)

    with zenoh.open(conf) as session:
        pubs = {t: session.declare_publisher(prefix + t) for t in ('clock', 'scan', 'odom', 'tf')}

        def on_cmd(sample):
            commands.put(bytes(sample.payload.to_bytes()))
        sub = session.declare_subscriber(prefix + 'cmd_vel', on_cmd)

        def publish():
            vel = robot.velocity[:, 0]
            for topic, raw in wire.state(step * period_ns, env.get_lidar_scan(), odom.pose, vel):
                pubs[topic].put(raw)

        def accept(raw):
            try:
                v, w = wire.twist(raw)
            except Exception:  # malformed: counted, never reaches the motors
                report['rejected'] += 1
                return None
            if not (math.isfinite(v) and math.isfinite(w)):
                report['rejected'] += 1
                return None
            report['commands'] += 1
            return (v, w)

        def advance(c):
            nonlocal step
            was = bool(robot.collision)
            env.step(np.array([[c[0]], [c[1]]]))
            odom.update(robot.state[:, 0])
            step += 1
            report['steps'] += 1
            report['collisions'] += int(robot.collision and not was)

        publish()
        wall0 = time.monotonic()
        last_cmd = None
        try:
            while not stop.is_set():
                if args.limit is not None and step * args.period >= args.limit:
                    break
                if args.lockstep:
                    try:
                        raw = commands.get(timeout=args.republish)
                    except queue.Empty:
                        publish()
                        continue
                    c = accept(raw)
                    if c is None:
                        continue
                    advance(c)
                    publish()
                else:
                    due = wall0 + (step + 1) * args.period / args.speed
                    while True:
                        left = due - time.monotonic()
                        if left <= 0 or stop.is_set():
                            break
                        try:
                            raw = commands.get(timeout=min(left, 0.05))
                            c = accept(raw)
                            if c is not None:
                                cmd, last_cmd = c, time.monotonic()
                        except queue.Empty:
                            pass
                        if last_cmd is not None and time.monotonic() - last_cmd >= args.watchdog:
                            cmd, last_cmd = (0.0, 0.0), None
                            report['watchdog_stops'] += 1
                    advance(cmd)
                    publish()
        finally:
            # The simulated robot moves only when stepped: once this loop ends it stands still.
            del sub
    report['time'] = step * args.period
    report['true_pose'] = [float(v) for v in robot.state[:3, 0]]
    print(json.dumps(report), file=sys.stderr)


if __name__ == '__main__':
    main()

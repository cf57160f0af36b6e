#!/usr/bin/env python3
"""Compare appeal's model trees with the peer learners on the same train/test splits.

For every data set and seed, the rows are split exactly as the peers' own script does
(numpy.random.default_rng(seed).permutation(n); the first round(frac*n) rows train), the two
halves are written once as CSV (for the Python/Weka peers, through ../shared/peers/modeltree_peers.py)
and once as ARFF (for `appeal learn --train --test`, and for timing Weka M5P as a whole process),
and every learner's test RMSE and MAE are collected. Prints Markdown tables of test RMSE and MAE
(mean ± sd over the seeds, mean leaves/rules), appeal's ratio to Weka M5P, and the training time:
whole-process wall time of `appeal learn` vs `java ... weka.classifiers.trees.M5P` on the same
split files (every seed, mean), beside Weka's own in-JVM "Time taken to build model".

Data sets:
  cpu, servo, autoMpg, boston   ../shared/data/regression/*.arff (real)
  diabetes, cpu_vendor, piecewise   the peers' CSVs (make_data.py writes them to /tmp/peers-data)
  nav_synth   SYNTHETIC navigation-like data generated here (7000 rows, seeded; see nav_synth())
  NAME=PATH   any CSV given with --csv (e.g. `appeal collect`'s data, target --target Duration);
              the target column is moved last, so appeal and the peers both read it as the target;
              columns that are not model inputs (ids, logs) are left out with --drop COL,COL

Setup (once; Weka from Debian plus a venv with the pinned Python peers, a few minutes):
    bash ../shared/peers/setup.sh /tmp/peers-venv
    /tmp/peers-venv/bin/python ../shared/peers/make_data.py            # -> /tmp/peers-data
    cargo build --release --bin appeal
Run:
    /tmp/peers-venv/bin/python scripts/compare_modeltrees.py --seeds 1-10
    /tmp/peers-venv/bin/python scripts/compare_modeltrees.py --datasets cpu,servo --seeds 1-3 \
        --appeal-flags="--smoothing" --learners weka_m5p,m5py
    # real navigation data from `appeal collect` (target Duration; Episode is an id, no input):
    /tmp/peers-venv/bin/python scripts/compare_modeltrees.py --datasets none \
        --csv nav_office=out/office.csv --csv nav_willow=out/willow.csv --target Duration \
        --drop Episode,Task --seeds 1-10 --no-timing
Without the peers installed, --learners none still runs appeal alone on the splits.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("APPEAL_SHARED", ROOT.parent / "shared"))
PEERS = SHARED / "peers" / "modeltree_peers.py"
WEKA_JAR = os.environ.get("WEKA_JAR", "/usr/share/java/weka.jar")
PEERS_DATA = Path(os.environ.get("PEERS_DATA", "/tmp/peers-data"))

ARFF_SETS = {"cpu": "weka_cpu.arff", "servo": "servo.arff", "autoMpg": "autoMpg.arff",
             "boston": "boston_housing.arff"}
CSV_SETS = ["diabetes", "cpu_vendor", "piecewise"]
DEFAULT_LEARNERS = "weka_m5p,weka_m5p_u,cubist_c1,m5py,lineartree,sk_linreg"


def nav_synth(n=7000, seed=7):
    """SYNTHETIC ApproachPoint-like durations (not robot data): path features -> seconds.

    The 1/2/4 m expansion sets the path length; the path's cells (5 cm) fall into free
    passages, passages and narrow passages, driven at 0.6, 0.35 and 0.15 m/s; a large initial
    angle means turning on the spot first; curvy paths and a slow start cost extra; noise is
    multiplicative (log-normal, sd ~8 %)."""
    rng = np.random.default_rng(seed)
    expansion = rng.choice([1.0, 2.0, 4.0], size=n)
    path_length = expansion * rng.uniform(1.0, 1.5, n)
    cells = np.round(path_length / 0.05)
    shares = rng.dirichlet([4.0, 2.0, 1.0], size=n)
    narrow = np.round(cells * shares[:, 2] * rng.uniform(0, 1.5, n).clip(0, 1))
    passage = np.round((cells - narrow) * shares[:, 1] / (shares[:, 0] + shares[:, 1]))
    free = cells - narrow - passage
    curvature = rng.uniform(0.55, 1.0, n)
    angle = np.abs(rng.normal(0, 1.0, n)).clip(0, np.pi)
    clearance = rng.uniform(0.25, 2.5, n)
    speed = rng.uniform(0.0, 0.6, n)
    t = (free * 0.05 / 0.6 + passage * 0.05 / 0.35 + narrow * 0.05 / 0.15
         + np.where(angle > 1.2, 1.5 + angle / 0.8, angle / 1.6)
         + 3.0 * (1.0 - curvature) * path_length
         + (0.6 - speed) / 0.5 + np.where(clearance < 0.5, 1.0, 0.0))
    t = t * np.exp(rng.normal(0, 0.08, n))
    return pd.DataFrame(dict(path_length=path_length, curvature=curvature, initial_angle=angle,
                             NarrowPassageCounter=narrow, PassageCounter=passage,
                             FreePassageCounter=free, min_clearance=clearance,
                             initial_speed=speed, expansion=expansion, time=t))


def read_arff(path):
    from scipy.io import arff
    data, _ = arff.loadarff(path)
    df = pd.DataFrame(data)
    for c in df.columns:
        if df[c].dtype == object:
            df[c] = df[c].str.decode("utf-8")
    return df


def load(name, workdir, extra=None, target=None, drop=()):
    """The data set as the peers see it: written to CSV and read back (so a nominal attribute
    with numeric-looking values, like autoMpg's cylinders, is numeric for every learner).
    `extra` maps --csv names to their files; their `target` column (default: the last) is moved
    last, where both `appeal learn` and the peers' script look for it."""
    if extra and name in extra:
        df = pd.read_csv(extra[name])
        missing = [c for c in drop if c not in df.columns]
        if missing:
            sys.exit(f"{extra[name]}: --drop names no column {', '.join(missing)} "
                     f"(columns: {', '.join(df.columns)})")
        df = df.drop(columns=list(drop))
        target = target or df.columns[-1]
        if target not in df.columns:
            sys.exit(f"{extra[name]}: no column {target!r} (columns: {', '.join(df.columns)})")
        df = df[[c for c in df.columns if c != target] + [target]]
        print(f"# {name}: {len(df)} rows; inputs {', '.join(df.columns[:-1])}; target {target}",
              file=sys.stderr)
    elif name in ARFF_SETS:
        df = read_arff(SHARED / "data" / "regression" / ARFF_SETS[name])
    elif name == "nav_synth":
        df = nav_synth()
    else:
        path = PEERS_DATA / f"{name}.csv"
        if not path.exists():
            sys.exit(f"{path} is missing: run ../shared/peers/make_data.py first")
        df = pd.read_csv(path)
    csv = Path(workdir, f"{name}.csv")
    df.to_csv(csv, index=False)
    return pd.read_csv(csv)


def arff_name(s):
    return "'" + str(s).replace("\\", "\\\\").replace("'", "\\'") + "'"


def write_arff(path, df, levels):
    """ARFF with the target last; object columns nominal over the given levels."""
    with open(path, "w") as f:
        f.write("@relation compare\n")
        for c in df.columns:
            typ = "{" + ",".join(arff_name(v) for v in levels[c]) + "}" if c in levels else "numeric"
            f.write(f"@attribute {arff_name(c)} {typ}\n")
        f.write("@data\n")
        cols = [df[c].map(arff_name) if c in levels else df[c].map(lambda v: repr(float(v)))
                for c in df.columns]
        for row in zip(*cols):
            f.write(",".join(row) + "\n")


def split(df, seed, frac, workdir, tag):
    idx = np.random.default_rng(seed).permutation(len(df))
    k = int(round(frac * len(df)))
    tr, te = df.iloc[idx[:k]].reset_index(drop=True), df.iloc[idx[k:]].reset_index(drop=True)
    levels = {c: sorted(set(tr[c]) | set(te[c])) for c in df.columns
              if not pd.api.types.is_numeric_dtype(df[c])}
    paths = {}
    for part, d in (("train", tr), ("test", te)):
        paths[part + "_csv"] = Path(workdir, f"{tag}.{part}.csv")
        paths[part + "_arff"] = Path(workdir, f"{tag}.{part}.arff")
        d.to_csv(paths[part + "_csv"], index=False)
        write_arff(paths[part + "_arff"], d, levels)
    return paths, len(tr), len(te)


def predict_model_json(model, df):
    """Predictions of a saved appeal model (format appeal-model-tree v1), computed here in
    Python from the JSON alone: an independent check of the RMSE that `appeal learn` prints.
    Split nodes send `x[feature] <= threshold` left; smoothing is already folded into the
    leaf models; a leaf's `bounds`, when present, clamp its predictions."""
    cols = {}
    for f in model["features"]:
        if f in df.columns:
            cols[f] = df[f].astype(float)
        else:  # an ARFF nominal attribute read by appeal as indicator columns `name=value`
            name, _, value = f.rpartition("=")
            if name not in df.columns:
                sys.exit(f"the model's feature {f!r} is not in the test data")
            cols[f] = (df[name].astype(str) == value).astype(float)
    X = pd.DataFrame(cols).to_numpy(dtype=float)
    nodes = model["nodes"]
    out = np.empty(len(X))
    for i, x in enumerate(X):
        n = nodes[0]
        while n["kind"] == "split":
            n = nodes[n["left"] if x[n["feature"]] <= n["threshold"] else n["right"]]
        lm = n["model"]
        y = lm["intercept"] + sum(t["coef"] * x[t["feature"]] for t in lm["terms"])
        if n.get("bounds") is not None:  # the leaf's clamp (--extrapolation)
            y = min(max(y, n["bounds"][0]), n["bounds"][1])
        out[i] = y
    return out


def run_appeal(appeal, paths, flags, workdir, tag):
    model = Path(workdir, f"{tag}.model.json")
    cmd = [appeal, "learn", "--train", str(paths["train_arff"]), "--test", str(paths["test_arff"]),
           "-o", str(model), "--force", "--quiet", *flags]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        sys.exit(f"appeal failed ({' '.join(cmd)}):\n{out.stderr}")
    test = re.search(r"^test\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)", out.stdout, re.M)
    rules = re.search(r"^(\d+) rules", out.stdout, re.M)
    m = json.loads(model.read_text())
    if m.get("format") == "appeal-model-tree" and m.get("version") == 1:
        te = pd.read_csv(paths["test_csv"])
        own = float(np.sqrt(np.mean((predict_model_json(m, te) - te.iloc[:, -1]) ** 2)))
        if abs(own - float(test.group(2))) > 1e-4 * max(1.0, own):
            sys.exit(f"{tag}: appeal printed test RMSE {test.group(2)}, the saved model gives {own}")
    return dict(learner="appeal", rmse=float(test.group(2)), mae=float(test.group(3)),
                r2=float(test.group(4)), leaves=int(rules.group(1)), proc_s=wall)


def run_peers(py, paths, learners):
    cmd = [py, str(PEERS), "--train", str(paths["train_csv"]), "--test", str(paths["test_csv"]),
           "--json", "--learners", learners]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"peers failed ({' '.join(cmd)}):\n{out.stderr}")
    return json.loads(out.stdout)["results"]


def time_m5p(paths):
    cmd = ["java", "-cp", WEKA_JAR, "weka.classifiers.trees.M5P",
           "-t", str(paths["train_arff"]), "-T", str(paths["test_arff"])]
    t0 = time.perf_counter()
    subprocess.run(cmd, capture_output=True, check=True)
    return time.perf_counter() - t0


def seeds_arg(s):
    out = []
    for part in s.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--datasets", default=",".join([*ARFF_SETS, *CSV_SETS, "nav_synth"]),
                    help="built-in data sets, comma-separated, or 'none' (only the --csv ones)")
    ap.add_argument("--csv", action="append", default=[], metavar="NAME=PATH",
                    help="also compare on this CSV (repeatable), e.g. nav_office=out/office.csv")
    ap.add_argument("--target", help="target column of the --csv files (default: the last)")
    ap.add_argument("--drop", default="", metavar="COL,COL",
                    help="columns of the --csv files that are not model inputs (left out)")
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("1-10"))
    ap.add_argument("--train-frac", type=float, default=0.7)
    ap.add_argument("--appeal", default=str(ROOT / "target" / "release" / "appeal"))
    ap.add_argument("--appeal-flags", default="", help="extra flags for `appeal learn`")
    ap.add_argument("--learners", default=DEFAULT_LEARNERS, help="peer learners, or 'none'")
    ap.add_argument("--python", default=sys.executable, help="python with the peers installed")
    ap.add_argument("--no-timing", action="store_true",
                    help="skip the whole-process timing of Weka M5P (one more JVM run per split)")
    ap.add_argument("--json-out", help="write every run's results here")
    ap.add_argument("--splits-dir", help="keep the split files here (default: a temporary folder)")
    ap.add_argument("--peers-cache", help="JSON of earlier --json-out runs: peer results found there "
                    "(same data, seed, learner) are reused instead of rerun")
    args = ap.parse_args()
    if not Path(args.appeal).exists():
        sys.exit(f"{args.appeal} is missing: cargo build --release --bin appeal (or --appeal PATH)")
    flags = args.appeal_flags.split()
    peers = [] if args.learners == "none" else args.learners.split(",")
    names = ["appeal", *peers]
    cache = {}
    if args.peers_cache and Path(args.peers_cache).exists():
        for r in json.loads(Path(args.peers_cache).read_text()):
            if r["learner"] != "appeal":
                cache[(r["data"], r["seed"], r["learner"])] = r
    runs, table = [], []
    with tempfile.TemporaryDirectory() as tmp:
        work = args.splits_dir or tmp
        os.makedirs(work, exist_ok=True)
        extra = {}
        for spec in args.csv:
            name, eq, path = spec.partition("=")
            if not eq or not name or not Path(path).exists():
                sys.exit(f"--csv {spec}: expected NAME=PATH to an existing CSV")
            extra[name] = path
        builtin = [] if args.datasets == "none" else args.datasets.split(",")
        for ds in [*builtin, *extra]:
            drop = [c for c in args.drop.split(",") if c] if ds in extra else []
            df = load(ds, work, extra, args.target, drop)
            per = {n: [] for n in names}
            mae = {n: [] for n in names}
            leaves = {n: [] for n in names}
            timing = []
            for seed in args.seeds:
                paths, ntr, nte = split(df, seed, args.train_frac, work, f"{ds}.s{seed}")
                res = [run_appeal(args.appeal, paths, flags, work, f"{ds}.s{seed}")]
                todo = [p for p in peers if (ds, seed, p) not in cache]
                if todo:
                    res += run_peers(args.python, paths, ",".join(todo))
                res += [{k: v for k, v in cache[(ds, seed, p)].items() if k not in ("data", "seed")}
                        for p in peers if p not in todo]
                for r in res:
                    per[r["learner"]].append(r["rmse"])
                    mae[r["learner"]].append(r["mae"])
                    leaves[r["learner"]].append(r["leaves"])
                    runs.append(dict(data=ds, seed=seed, **r))
                if "weka_m5p" in peers and not args.no_timing:
                    # Both as whole processes on the same ARFF files, back to back; plus Weka's
                    # own build time (JVM start-up and file reading excluded).
                    m5p = next(r for r in res if r["learner"] == "weka_m5p")
                    timing.append((res[0]["proc_s"], time_m5p(paths), m5p["train_s"]))
            mean = {n: statistics.mean(v) for n, v in per.items()}
            sd = lambda v: statistics.stdev(v) if len(v) > 1 else 0.0  # noqa: E731
            row = dict(data=ds, n=f"{ntr}/{nte}", mean=mean,
                       sd={n: sd(v) for n, v in per.items()},
                       mae={n: statistics.mean(v) for n, v in mae.items()},
                       mae_sd={n: sd(v) for n, v in mae.items()},
                       leaves={n: statistics.mean(v) for n, v in leaves.items()}, timing=timing)
            table.append(row)
            ratio = f" ratio {mean['appeal'] / mean['weka_m5p']:.3f}" if "weka_m5p" in mean else ""
            print(f"# {ds}: appeal {mean['appeal']:.4g}{ratio}", file=sys.stderr)
    if args.json_out:
        Path(args.json_out).write_text(json.dumps(runs, indent=1))
    print(f"Test RMSE, mean ± sd over seeds {args.seeds[0]}–{args.seeds[-1]} "
          f"(train fraction {args.train_frac}); appeal flags: `{args.appeal_flags or '(defaults)'}`\n")
    head = "| data (train/test) | " + " | ".join(names) + (" | appeal / M5P |" if "weka_m5p" in peers else " |")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for r in table:
        cells = [f"{r['mean'][n]:.4g} ± {r['sd'][n]:.2g} ({r['leaves'][n]:.1f})" for n in names]
        ratio = f" | {r['mean']['appeal'] / r['mean']['weka_m5p']:.3f}" if "weka_m5p" in peers else ""
        print(f"| {r['data']} ({r['n']}) | " + " | ".join(cells) + ratio + " |")
    print("\nTest MAE, mean ± sd over the same seeds\n")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for r in table:
        cells = [f"{r['mae'][n]:.4g} ± {r['mae_sd'][n]:.2g}" for n in names]
        ratio = f" | {r['mae']['appeal'] / r['mae']['weka_m5p']:.3f}" if "weka_m5p" in peers else ""
        print(f"| {r['data']} ({r['n']}) | " + " | ".join(cells) + ratio + " |")
    if any(r["timing"] for r in table):
        print("\nTraining time, seconds, mean over the seeds (one run each): `appeal learn` and "
              "`java weka.classifiers.trees.M5P` as whole processes on the same files, and Weka's "
              "in-JVM build time\n")
        print("| data | appeal process | M5P process | M5P build (in JVM) "
              "| M5P process / appeal | M5P build / appeal |\n|---|---|---|---|---|---|")
        for r in table:
            if r["timing"]:
                a, w, b = (statistics.mean(x) for x in zip(*r["timing"]))
                print(f"| {r['data']} | {a:.3f} | {w:.3f} | {b:.3f} | {w / a:.0f}× | {b / a:.1f}× |")


if __name__ == "__main__":
    main()

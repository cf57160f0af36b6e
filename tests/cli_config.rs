//! `--config AGENT.toml`: the same execution-layer file for `run`, `serve` and `experiment`,
//! checked before anything runs, with the file and the field named.

mod common;
use common::appeal;

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_owned()
}

#[test]
fn serve_refuses_a_bad_agent_config_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(&dir, "agent.toml", "[coded]\nnear = -1.0\n");
    let o = appeal(&["serve", "--config", &bad, "--port", "0"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("coded.near"), "{err}");
    let typo = write(&dir, "typo.toml", "[projection]\nmax_node = 5\n");
    let o = appeal(&["serve", "--config", &typo, "--port", "0"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("typo.toml") && err.contains("max_node"),
        "{err}"
    );
}

#[test]
fn run_refuses_a_projection_horizon_in_the_config() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(&dir, "agent.toml", "[projection]\nhorizon = 2\n");
    let out = dir.path().join("out");
    let o = appeal(&[
        "run",
        "--config",
        &bad,
        "--sequence",
        "g0,g1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("projection.horizon"), "{err}");
}

#[test]
fn experiment_takes_the_agent_config_and_records_it() {
    let dir = tempfile::tempdir().unwrap();
    let exp = write(
        &dir,
        "tiny.toml",
        "name = \"tiny\"\n[scenario]\ntour = [\"g0\", \"g2\"]\n[collect]\nexamples = 30\n\
         tasks_per_episode = 2\n[evaluate]\nmethods = [\"default\", \"coded\"]\nruns = 1\n\
         [stats]\nresamples = 99\n",
    );
    let bad = write(&dir, "bad.toml", "control_period = 5.0\n");
    let out = dir.path().join("out");
    let o = appeal(&[
        "experiment",
        &exp,
        "--config",
        &bad,
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("control_period"), "{err}");

    let good = write(&dir, "agent.toml", "[coded]\nnear = 1.2\n");
    let o = appeal(&[
        "experiment",
        &exp,
        "--config",
        &good,
        "-o",
        out.to_str().unwrap(),
        "--force",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("agent.toml"), "{config}");
}

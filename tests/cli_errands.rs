//! `appeal run --visit` and `appeal errands`: bad rounds are clear errors naming the flag or the
//! goal; a small round runs in every order and the projected one is announced with its time.

mod common;
use common::{appeal, write_model};

fn text(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn fails_with(args: &[&str], needle: &str) {
    let out = appeal(args);
    let t = text(&out);
    assert!(!out.status.success(), "{args:?} succeeded: {t}");
    assert!(t.contains(needle), "{args:?}: `{needle}` not in {t}");
    assert!(!t.contains("panicked"), "{t}");
}

#[test]
fn visit_errors_name_the_flag_or_the_goal() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("o");
    let o = o.to_str().unwrap();
    fails_with(
        &["run", "--visit", "g1", "-o", o],
        "--visit needs at least two goals",
    );
    fails_with(&["run", "--visit", "g1,g2,g1", "-o", o], "goal `g1` twice");
    fails_with(
        &["run", "--visit", "g1,nowhere", "-o", o],
        "no goal named `nowhere`",
    );
    fails_with(
        &["run", "--visit", "g1,g2", "--order", "projected", "-o", o],
        "--order projected needs a learned cost model",
    );
    fails_with(
        &["run", "--visit", "g1,g2", "--order", "fast", "-o", o],
        "unknown order `fast`",
    );
    fails_with(
        &["run", "--sequence", "g1,g2", "--visit", "g1,g2", "-o", o],
        "--sequence",
    );
    fails_with(&["run", "--order", "nearest", "-o", o], "--visit");
    fails_with(
        &["errands", "--model", "missing.json", "-o", o],
        "missing.json",
    );
}

#[test]
fn a_small_round_runs_in_each_order() {
    let dir = tempfile::tempdir().unwrap();
    let model = write_model(dir.path());
    for order in ["given", "nearest", "projected"] {
        let o = dir.path().join(order);
        let out = appeal(&[
            "run",
            "--visit",
            "g0,g5,g2",
            "--order",
            order,
            "--model",
            model.to_str().unwrap(),
            "-o",
            o.to_str().unwrap(),
        ]);
        let t = text(&out);
        assert!(out.status.success(), "{t}");
        assert!(t.contains(&format!("order {order}: g0 → ")), "{t}");
        assert!(!t.contains("ignoring it"), "{t}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["tasks"].as_array().unwrap().len(), 2, "{t}");
        if order == "projected" {
            assert!(
                t.contains("projected ") && t.contains("6 projections"),
                "{t}"
            );
        }
    }
}

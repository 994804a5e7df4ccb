//! `simulate --scenario lift|pull` (issue 15): the slip scenarios from the command line.
//!
//! Physics check, independent of the detector: a 0.2 kg object gripped at 1 N by two pads with
//! μ_s = 0.8 can hold at most 2·μ_s·N = 1.6 N of friction against its 1.96 N weight, so without
//! the reflex it must slip and fall; with the reflex (the grip raised on slip) it is held.

mod common;

#[test]
fn the_reflex_keeps_an_object_that_friction_alone_cannot_hold() {
    let args = |d: &'static str| {
        vec![
            "simulate",
            "--scenario",
            "lift",
            "--mass",
            "0.2",
            "--friction",
            "0.8",
            "--target",
            "1",
            "--slip-detection",
            d,
            "--format",
            "json",
        ]
    };
    let off = common::json(&args("off"));
    assert_eq!(off["dropped"], true, "{off}");
    assert_eq!(off["slip_count"], 0);
    let on = common::json(&args("on"));
    assert_eq!(on["dropped"], false, "{on}");
    assert!(on["slip_count"].as_u64().unwrap() >= 1);
    assert!(on["extra_force"].as_f64().unwrap() > 0.0);
    // Detected no later than 40 ms after gross slip began (issue 15's worst case).
    assert!(
        on["latency_gross"].as_f64().is_none_or(|l| l <= 0.040),
        "{on}"
    );
}

#[test]
fn the_text_summary_says_how_the_sequencer_ended() {
    // A 0.3 kg object at 1.75 N, μ 0.6, seed 1: the reflex raises the target on every slip the
    // detector reports; the text must give the sequencer's last state as the JSON does.
    let base = [
        "simulate",
        "--scenario",
        "lift",
        "--mass",
        "0.3",
        "--friction",
        "0.6",
        "--target",
        "1.75",
        "--seed",
        "1",
    ];
    let json = common::json(&[&base[..], &["--format", "json"]].concat());
    let state = json["final_state"].as_str().unwrap().to_string();
    let text = common::stdout(&base);
    assert!(
        text.contains(&format!("sequencer ended       {state}\n")),
        "{text}"
    );
}

#[test]
fn slip_flags_are_checked() {
    for (args, want) in [
        (
            vec!["simulate", "--scenario", "lift", "--mass", "-1"],
            "slip.mass",
        ),
        (
            vec!["simulate", "--scenario", "impact", "--mass", "1"],
            "--mass applies",
        ),
        (
            vec!["simulate", "--scenario", "lift", "--pull-rate", "2"],
            "--pull-rate applies",
        ),
        (
            vec!["simulate", "--scenario", "pull", "--pull-rate", "0"],
            "--pull-rate 0",
        ),
    ] {
        let (code, err) = common::fails(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

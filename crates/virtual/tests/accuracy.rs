//! The force-accuracy contract of issue 13 on the default gripper (`Apparatus::rhino_xr1`):
//! the steady force achieved is within 2 % of the request for 0.5–20 N.
//!
//! Independent check: the achieved force is the **plant's own contact force** (the simulated
//! physics: linkage spring, Zener object), read a settle time of 30 object relaxation times (2 s)
//! after the firmware reported `reached_goal`, never the firmware's reading. The tolerance is
//! the contract's 2 % of the request. Objects are the accuracy table's (stiffness factors 0.5,
//! 1 and 2 of the apparatus's object). The steady hold must also be still: the commanded duty
//! over the last 200 ms is 0 (the self-locking gear holds, the motor does not chatter).

use piezogrip_plant::Apparatus;
use piezogrip_virtual::accuracy::{DeviceConfig, MonteCarlo, monte_carlo, simulate_table};

const FORCES: [f64; 6] = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0];

#[test]
fn steady_force_within_2_percent_of_the_request_from_half_a_newton_to_twenty() {
    let rows = simulate_table(
        &Apparatus::rhino_xr1(),
        &FORCES,
        &[0.5, 1.0, 2.0],
        0,
        &DeviceConfig::default(),
    )
    .unwrap();
    assert_eq!(rows.len(), FORCES.len() * 3);
    let mut bad = Vec::new();
    for r in &rows {
        let ok = r.reached_goal
            && !r.stalled
            && (r.achieved - r.requested).abs() <= 0.02 * r.requested
            && r.steady_duty == Some(0.0);
        if !ok {
            bad.push(format!(
                "k×{} {} N: plant {:.4} N ({:+.2} %), reached {}, stalled {}, steady duty {:?}, re-entries {:?}",
                r.stiffness_factor,
                r.requested,
                r.achieved,
                r.error_percent,
                r.reached_goal,
                r.stalled,
                r.steady_duty,
                r.hold_reentries
            ));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn a_simulated_grasp_is_deterministic() {
    let a = simulate_table(
        &Apparatus::rhino_xr1(),
        &[1.0],
        &[1.0],
        7,
        &DeviceConfig::default(),
    )
    .unwrap();
    let b = simulate_table(
        &Apparatus::rhino_xr1(),
        &[1.0],
        &[1.0],
        7,
        &DeviceConfig::default(),
    )
    .unwrap();
    assert_eq!(a[0].achieved.to_bits(), b[0].achieved.to_bits());
    assert_eq!(a[0].time_to_force, b[0].time_to_force);
}

#[test]
fn monte_carlo_summaries_are_the_medians_and_extremes_of_their_rows() {
    let mc = MonteCarlo {
        spread: 0.2,
        draws: 3,
        seed: 11,
    };
    let (rows, sums) = monte_carlo(
        &Apparatus::rhino_xr1(),
        &[1.0, 5.0],
        mc,
        &DeviceConfig::default(),
    )
    .unwrap();
    assert_eq!(rows.len(), 6);
    assert_eq!(sums.len(), 2);
    for s in &sums {
        let mine: Vec<_> = rows.iter().filter(|r| r.requested == s.requested).collect();
        assert_eq!(s.draws, 3);
        assert_eq!(s.failed, 0, "{s:?}");
        // Three draws: the median is the middle one, by brute force.
        let mut e: Vec<f64> = mine.iter().map(|r| r.error_percent.abs()).collect();
        e.sort_by(f64::total_cmp);
        assert_eq!(s.median_error_percent, e[1]);
        assert_eq!(s.worst_error_percent.abs(), e[2]);
        let tf = mine
            .iter()
            .map(|r| r.time_to_force.unwrap())
            .fold(0.0, f64::max);
        assert_eq!(s.worst_time_to_force, tf);
        // The draws differ (the spread reaches the plant).
        assert!(mine[0].stiffness != mine[1].stiffness);
    }
    // Out-of-range spread and count are errors naming the parameter.
    let e = monte_carlo(
        &Apparatus::rhino_xr1(),
        &[1.0],
        MonteCarlo { spread: 2.0, ..mc },
        &DeviceConfig::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("spread"), "{e}");
}

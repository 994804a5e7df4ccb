//! Which runs of issue 15's slip set are dropped with the reflex on, with what they did:
//! `cargo run --release -p piezogrip-sim --example slip_drops` (nothing printed: none dropped).
use piezogrip_plant::Apparatus;
use piezogrip_sim::slip::{run_slip, slip_set};

fn main() {
    let app = Apparatus::rhino_xr1();
    for (i, o) in slip_set(200, 15).into_iter().enumerate() {
        let r = run_slip(&app, &o, false).unwrap();
        let s = &r.summary;
        if s.dropped {
            println!(
                "{i} {:?} m={:.3} mu={:.2} grip={:.2} need={:.2} slips={} extra={:.2} state={} gross={:?} det={:?}",
                s.scenario,
                s.mass,
                s.static_friction,
                s.grip,
                s.mass * 9.81 / (2.0 * s.static_friction),
                s.slip_count,
                s.extra_force,
                s.final_state,
                s.gross_onset,
                s.detector.as_ref().and_then(|d| d.detected_at)
            );
        }
    }
}

//! Probe: one lift run's trace every 20 ms (development aid): `slip_probe mass mu grip`.
use piezogrip_plant::Apparatus;
use piezogrip_sim::slip::{SlipOptions, run_slip};

fn main() {
    let app = Apparatus::rhino_xr1();
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let o = SlipOptions::lift(a[0], a[1], a[2], true, 1);
    let r = run_slip(&app, &o, true).unwrap();
    for row in r.rows.iter().step_by(200) {
        println!(
            "{:.3} F={:.2} W={:.2} z={:.2}mm v={:.1}mm/s film={:.4} cusum={:.1}",
            row.time,
            row.force,
            row.load,
            row.displacement * 1e3,
            row.velocity * 1e3,
            row.film,
            row.cusum
        );
    }
    println!("{:?}", r.summary);
}

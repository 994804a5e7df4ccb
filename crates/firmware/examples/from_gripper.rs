//! The firmware configured from a gripper file: `piezogrip firmware-config --format rust` emits
//! the gripper's `[controller]` as `CONTROLLER: ControllerConfig` and `GRASP: GraspConfig`
//! consts, and this example includes such a file — the default gripper's, committed under
//! `examples/gripper_config/` (the CLI's `firmware_config` tests regenerate it and fail on any
//! difference) — builds the controller and the grasp sequencer from it, and runs one sample.
//!
//! To configure your own gripper, regenerate the file from yours:
//!
//! ```text
//! piezogrip firmware-config --gripper gripper.toml --format rust \
//!     --out crates/firmware/examples/gripper_config/rhino_xr1.rs --force
//! cargo run -p piezogrip-firmware --example from_gripper
//! ```

mod config {
    include!("gripper_config/rhino_xr1.rs");
}

use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{ForceController, Grasp, SensorReadings};

fn main() {
    let mut controller = match ForceController::try_new(config::CONTROLLER) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("the emitted configuration is refused: {e}");
            std::process::exit(1);
        }
    };
    controller.set_setpoint(Newtons(2.7));
    // The gauge at its bias (no force yet) and a quiet film: the law asks to close.
    let bias = config::CONTROLLER.gauge.bias;
    let out = controller.update(SensorReadings::new(bias, Some(Volts(0.0)), 0));
    println!(
        "K = {}, ℓ = {}, sample period {} s: first duty {:.3} ({:?})",
        config::CONTROLLER.gain,
        config::CONTROLLER.rate_gain,
        config::CONTROLLER.sample_period.0,
        out.duty.get(),
        out.direction
    );
    match Grasp::try_new(config::GRASP) {
        Ok(g) => println!("grasp sequencer ready: {:?}", g.status().state),
        Err(e) => {
            eprintln!("the emitted grasp configuration is refused: {e}");
            std::process::exit(1);
        }
    }
}

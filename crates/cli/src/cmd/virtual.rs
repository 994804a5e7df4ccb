//! `piezogrip virtual`: serve the device link over TCP from the host-built firmware driving the
//! simulated apparatus (`piezogrip-virtual`), or with `--pil` from the firmware image under QEMU
//! (`piezogrip_pil::QemuFirmware`).
//!
//! Ctrl-C (SIGINT, SIGTERM, SIGHUP) shuts the server down, which kills the emulator, and exits
//! with 130. (A SIGKILL cannot be handled: the emulator is then left running; QEMU 7.2 has no
//! `-run-with exit-with-parent`.) A failure of the device loop (an emulator that exited or hung, a diverged plant) is
//! reported at once; the server keeps telling connecting clients that the firmware halted until
//! the duration ends or the process is interrupted, and the command then fails (exit 1).

use crate::args::{VirtualArgs, finite};
use crate::error::{CliError, Result, usage_msg};
use crate::output::note;
use piezogrip_pil::{QemuFirmware, QemuOptions, default_image};
use piezogrip_virtual::{Firmware, Pace, Server, ServerOptions};
use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The firmware image at `path` booted on QEMU: a missing image or emulator, or a file that is
/// not an ELF, is a usage error naming what to build or install.
fn boot(a: &VirtualArgs) -> Result<QemuFirmware> {
    let timeout = finite("--pil-timeout", a.pil_timeout)?;
    if !(timeout > 0.0 && timeout <= 3600.0) {
        return Err(usage_msg(format!(
            "--pil-timeout {timeout}: expected a time in (0, 3600] s"
        )));
    }
    let image = a.image.clone().unwrap_or_else(default_image);
    if image.is_file() && !is_elf(&image) {
        return Err(usage_msg(format!(
            "--image {}: not an ELF file (expected the firmware image `bash .ci/cross.sh` builds, {})",
            image.display(),
            default_image().display()
        )));
    }
    QemuFirmware::boot(&QemuOptions {
        image,
        qemu: a.qemu.clone(),
        icount: false,
        timeout: Duration::from_secs_f64(timeout),
    })
    .map_err(|e| match e {
        piezogrip_pil::Error::MissingImage(_) | piezogrip_pil::Error::MissingTool { .. } => {
            CliError::Usage(anyhow::Error::new(e))
        }
        other => CliError::Failure(anyhow::Error::new(other).context("booting the firmware image")),
    })
}

fn is_elf(p: &Path) -> bool {
    use std::io::Read;
    let mut magic = [0u8; 4];
    std::fs::File::open(p).is_ok_and(|mut f| f.read_exact(&mut magic).is_ok())
        && magic == *b"\x7fELF"
}

pub fn run(a: VirtualArgs) -> Result<()> {
    let listen: SocketAddr = a.listen.parse().map_err(|_| {
        usage_msg(format!(
            "--listen {}: expected an address and port such as 127.0.0.1:7400",
            a.listen
        ))
    })?;
    if !a.allow_remote && !listen.ip().is_loopback() {
        return Err(usage_msg(format!(
            "--listen {listen}: not a loopback address; add --allow-remote to serve other machines"
        )));
    }
    let pace = Pace::parse(&a.pace)
        .ok_or_else(|| usage_msg(format!("--pace {}: expected realtime or fast", a.pace)))?;
    let gap = finite("--gap", a.gap)?;
    let client_timeout = finite("--client-timeout", a.client_timeout)?;
    if !(client_timeout > 0.0 && client_timeout <= 60.0) {
        return Err(usage_msg(format!(
            "--client-timeout {client_timeout}: expected a time in (0, 60] s"
        )));
    }
    let duration = match a.duration {
        Some(d) => {
            let d = finite("--duration", d)?;
            if !(d > 0.0 && d <= 1e6) {
                return Err(usage_msg(format!(
                    "--duration {d}: expected a time in (0, 1e6] s"
                )));
            }
            Some(Duration::from_secs_f64(d))
        }
        None => None,
    };
    let apparatus = a.apparatus.load()?;
    // Installed before QEMU starts, so that an interrupt from here on shuts it down.
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let i = interrupted.clone();
        // Failing to install (a handler already set) only loses the graceful stop.
        let _ = ctrlc::set_handler(move || i.store(true, Ordering::SeqCst));
    }
    let firmware: Box<dyn Firmware> = if a.pil {
        Box::new(boot(&a)?)
    } else {
        piezogrip_virtual::host_firmware()
    };
    let what = firmware.describe();
    let options = ServerOptions {
        apparatus,
        pace,
        gap,
        seed: a.noise.seed,
        client_timeout: Duration::from_secs_f64(client_timeout),
        allow_remote: a.allow_remote,
        log: true,
        ..ServerOptions::default()
    };
    let server = Server::start_with(
        listen,
        match &a.gripper_firmware {
            Some((hz, config)) => options.with_firmware_config(*hz, config),
            None => options,
        },
        firmware,
    )
    .map_err(|e| match e {
        piezogrip_virtual::Error::InvalidOption { .. } | piezogrip_virtual::Error::Plant(_) => {
            CliError::Usage(anyhow::Error::new(e))
        }
        other => CliError::Failure(anyhow::Error::new(other).context("virtual gripper")),
    })?;
    note(format_args!(
        "virtual gripper listening on {} (pace {}, {what}); connect with `piezogrip device --connect tcp:{} status`",
        server.local_addr(),
        a.pace,
        server.local_addr()
    ));
    let start = Instant::now();
    let mut failure = None;
    loop {
        std::thread::sleep(Duration::from_millis(20));
        if failure.is_none()
            && let Some(f) = server.failure()
        {
            note(format_args!(
                "virtual gripper: the device stopped: {f}; clients are told the firmware halted (Ctrl-C to stop)"
            ));
            failure = Some(f);
        }
        if interrupted.load(Ordering::SeqCst) || duration.is_some_and(|d| start.elapsed() >= d) {
            break;
        }
    }
    let s = server.stats();
    note(format_args!(
        "served {} connections, {} frames, {} bad frames, {} refused commands, {} goals, {} link losses, {} telemetry frames ({} dropped)",
        s.connections,
        s.frames,
        s.bad_frames,
        s.refused,
        s.goals_finished,
        s.link_losses,
        s.telemetry_sent,
        s.dropped
    ));
    server.shutdown();
    // Interrupted first: Ctrl-C on a terminal reaches QEMU too (one process group), whose exit
    // the server may have seen as a failure a moment before.
    if interrupted.load(Ordering::SeqCst) {
        std::process::exit(130);
    }
    if let Some(f) = failure {
        return Err(CliError::Failure(anyhow::anyhow!("virtual gripper: {f}")));
    }
    Ok(())
}

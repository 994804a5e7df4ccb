//! `piezogrip virtual`: serve the device link over TCP from the host-built firmware driving the
//! simulated apparatus (`piezogrip-virtual`).

use crate::args::{VirtualArgs, finite};
use crate::cmd::simulate::load_apparatus;
use crate::error::{CliError, Result, usage_msg};
use crate::output::note;
use piezogrip_virtual::{Pace, Server, ServerOptions};
use std::net::SocketAddr;
use std::time::{Duration, Instant};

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
    let apparatus = load_apparatus(a.apparatus.path.as_deref())?;
    let server = Server::start(
        listen,
        ServerOptions {
            apparatus,
            pace,
            gap,
            seed: a.noise.seed,
            client_timeout: Duration::from_secs_f64(client_timeout),
            allow_remote: a.allow_remote,
            log: true,
            ..ServerOptions::default()
        },
    )
    .map_err(|e| match e {
        piezogrip_virtual::Error::InvalidOption { .. } | piezogrip_virtual::Error::Plant(_) => {
            CliError::Usage(anyhow::Error::new(e))
        }
        other => CliError::Failure(anyhow::Error::new(other).context("virtual gripper")),
    })?;
    note(format_args!(
        "virtual gripper listening on {} (pace {}); connect with `piezogrip device --connect tcp:{} status`",
        server.local_addr(),
        a.pace,
        server.local_addr()
    ));
    let start = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(100));
        if let Some(f) = server.failure() {
            return Err(CliError::Failure(anyhow::anyhow!("virtual gripper: {f}")));
        }
        if duration.is_some_and(|d| start.elapsed() >= d) {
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
    Ok(())
}

//! Helpers shared by the link's integration tests.
#![allow(dead_code)]

use piezogrip_link::{Command, Device, LinkError, NoMeter, Refusal, Reply};

/// Sends `cmd` and asserts the device acknowledged it.
pub fn ack(d: &mut Device, cmd: Command) {
    let r = d.command(cmd, &mut NoMeter).0;
    assert!(matches!(r, Reply::Ack(_)), "{cmd:?}: {r:?}");
}

/// The refusal in `r`, if it is one.
pub fn refused(r: Reply) -> Option<Refusal> {
    match r {
        Reply::Error(LinkError::Refused { reason, .. }) => Some(reason),
        _ => None,
    }
}

/// Sends `cmd`; the device's refusal, if it refused.
pub fn refusal(d: &mut Device, cmd: Command) -> Option<Refusal> {
    refused(d.command(cmd, &mut NoMeter).0)
}

//! Starting and stopping QEMU, and the link on its UART.

use crate::error::{Error, Result, io};
use piezogrip_link::{Command, Decoder, MAX_ENCODED, Reply, encode};
use std::io::{Read, Write};
use std::net::{Ipv4Addr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};

/// Where `bash .ci/cross.sh` leaves the QEMU image.
pub fn default_image() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware-m4/target/thumbv7em-none-eabihf/release/piezogrip-firmware-m4")
}

/// How to run QEMU.
#[derive(Debug, Clone, PartialEq)]
pub struct QemuOptions {
    /// The ELF image.
    pub image: PathBuf,
    /// The emulator (default `qemu-system-arm`).
    pub qemu: PathBuf,
    /// Deterministic instruction counting (`-icount shift=0,sleep=off`): 1 ns per instruction,
    /// for the instruction budget. Slower.
    pub icount: bool,
    /// How long to wait for any answer (boot included).
    pub timeout: Duration,
}

impl Default for QemuOptions {
    fn default() -> Self {
        Self {
            image: default_image(),
            qemu: PathBuf::from("qemu-system-arm"),
            icount: false,
            timeout: Duration::from_secs(5),
        }
    }
}

/// A running QEMU with the image; killed on drop.
#[derive(Debug)]
pub struct Qemu {
    child: Child,
    link: Link,
    /// What the image said at boot: the size of its controller state, bytes.
    pub state_bytes: u32,
}

/// The device link over the UART's socket: one request, one answer, each within the timeout.
#[derive(Debug)]
pub struct Link {
    stream: TcpStream,
    decoder: Decoder,
    buf: Vec<u8>,
    pos: usize,
    timeout: Duration,
    telemetry: Vec<piezogrip_link::Telemetry>,
}

impl Qemu {
    /// Boots the image and waits for its `Ready`.
    pub fn boot(opts: &QemuOptions) -> Result<Self> {
        if !opts.image.is_file() {
            return Err(Error::MissingImage(opts.image.clone()));
        }
        let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
            .map_err(io("cannot listen on 127.0.0.1"))?;
        let port = listener.local_addr().map_err(io("socket address"))?.port();
        let mut cmd = Process::new(&opts.qemu);
        cmd.args(["-M", "mps2-an386", "-nodefaults", "-display", "none"])
            .args(["-monitor", "none", "-serial", "chardev:link"])
            .arg("-chardev")
            .arg(format!(
                "socket,id=link,host=127.0.0.1,port={port},nodelay=on"
            ))
            .arg("-kernel")
            .arg(&opts.image)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        if opts.icount {
            cmd.args(["-icount", "shift=0,sleep=off"]);
        }
        let mut child = cmd.spawn().map_err(|e| Error::MissingTool {
            tool: opts.qemu.display().to_string(),
            why: e.to_string(),
            install: "apt-get install qemu-system-arm",
        })?;
        let stream = match accept(&listener, &mut child, opts.timeout) {
            Ok(s) => s,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(e);
            }
        };
        stream.set_nodelay(true).map_err(io("TCP_NODELAY"))?;
        let mut link = Link {
            stream,
            decoder: Decoder::new(),
            buf: vec![0; 4096],
            pos: 0,
            timeout: opts.timeout,
            telemetry: Vec::new(),
        };
        link.buf.clear();
        let mut q = Self {
            child,
            link,
            state_bytes: 0,
        };
        match q.receive("at boot")? {
            Reply::Ready {
                version,
                state_bytes,
            } if version == piezogrip_link::VERSION => q.state_bytes = state_bytes,
            other => {
                return Err(Error::Unexpected {
                    got: format!("{other:?}"),
                    to: "boot (expected Ready with this protocol version)".into(),
                });
            }
        }
        Ok(q)
    }

    /// Sends `cmd` and returns the answer (telemetry frames are kept aside).
    pub fn request(&mut self, cmd: &Command) -> Result<Reply> {
        let context = format!("to {:?}", cmd.kind());
        self.link.send(cmd)?;
        self.receive(&context)
    }

    fn receive(&mut self, context: &str) -> Result<Reply> {
        match self.link.receive(context) {
            Ok(Reply::Halted) => Err(Error::Halted(context.into())),
            Ok(r) => Ok(r),
            Err(e) => Err(self.diagnose(e, context)),
        }
    }

    /// A link failure is reported as a crash when QEMU has exited (waiting up to 200 ms for
    /// the exit to show after a socket error: a killed emulator's socket closes first).
    fn diagnose(&mut self, e: Error, context: &str) -> Error {
        if matches!(e, Error::Io { .. }) {
            let start = Instant::now();
            while matches!(self.child.try_wait(), Ok(None))
                && start.elapsed() < Duration::from_millis(200)
            {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        match self.child.try_wait() {
            Ok(Some(status)) => Error::Crashed {
                status: status.to_string(),
                context: context.into(),
                stderr: stderr_of(&mut self.child),
            },
            _ => e,
        }
    }

    /// Sends `cmd` and returns its answer and, when `then_telemetry`, the telemetry frame the
    /// device sends right after it (a `Sample` whose telemetry is due), within the timeout
    /// each. A telemetry frame that arrived unasked before the answer is an error (the
    /// caller's count of due telemetry is off).
    pub fn exchange(
        &mut self,
        cmd: &Command,
        then_telemetry: bool,
    ) -> Result<(Reply, Option<Reply>)> {
        if !self.link.telemetry.is_empty() {
            return Err(Error::Unexpected {
                got: format!("{} unasked telemetry frame(s)", self.link.telemetry.len()),
                to: format!("{:?}", cmd.kind()),
            });
        }
        let reply = self.request(cmd)?;
        if !then_telemetry || !matches!(reply, Reply::Drive(_)) {
            return Ok((reply, None));
        }
        let context = format!("(telemetry) to {:?}", cmd.kind());
        match self.link.next_frame(&context) {
            Ok(Reply::Telemetry(t)) => Ok((reply, Some(Reply::Telemetry(t)))),
            Ok(Reply::Halted) => Err(Error::Halted(context)),
            Ok(other) => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: format!("{:?} (expected its telemetry)", cmd.kind()),
            }),
            Err(e) => Err(self.diagnose(e, &context)),
        }
    }

    /// The emulator's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Whether the emulator is still running (`false`: it exited, e.g. killed).
    pub fn is_running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// The link (telemetry frames received so far are in [`Link::take_telemetry`]).
    pub fn link(&mut self) -> &mut Link {
        &mut self.link
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn stderr_of(child: &mut Child) -> String {
    let mut s = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut s);
    }
    s.trim().to_string()
}

fn accept(listener: &TcpListener, child: &mut Child, timeout: Duration) -> Result<TcpStream> {
    listener
        .set_nonblocking(true)
        .map_err(io("non-blocking listener"))?;
    let start = Instant::now();
    loop {
        match listener.accept() {
            Ok((s, _)) => {
                s.set_nonblocking(false).map_err(io("blocking socket"))?;
                return Ok(s);
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) => return Err(io("accepting QEMU's UART connection")(e)),
        }
        if let Ok(Some(status)) = child.try_wait() {
            return Err(Error::Crashed {
                status: status.to_string(),
                context: "before connecting its UART".into(),
                stderr: stderr_of(child),
            });
        }
        if start.elapsed() > timeout {
            return Err(Error::Timeout {
                timeout_ms: timeout.as_millis(),
                context: "waiting for QEMU to connect its UART".into(),
            });
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

impl Link {
    /// Sends one frame.
    pub fn send(&mut self, cmd: &Command) -> Result<()> {
        let mut out = [0u8; MAX_ENCODED];
        let n = encode(cmd, &mut out).map_err(Error::Device)?;
        self.stream
            .write_all(&out[..n])
            .map_err(io("writing to the UART socket"))
    }

    /// Telemetry frames received since the last call.
    pub fn take_telemetry(&mut self) -> Vec<piezogrip_link::Telemetry> {
        std::mem::take(&mut self.telemetry)
    }

    /// The next non-telemetry frame, within the timeout. A frame the host cannot decode is an
    /// error naming why.
    pub fn receive(&mut self, context: &str) -> Result<Reply> {
        self.frame(context, true)
    }

    /// The next frame, telemetry included, within the timeout.
    pub fn next_frame(&mut self, context: &str) -> Result<Reply> {
        self.frame(context, false)
    }

    fn frame(&mut self, context: &str, telemetry_aside: bool) -> Result<Reply> {
        let deadline = Instant::now() + self.timeout;
        loop {
            while self.pos < self.buf.len() {
                let b = self.buf[self.pos];
                self.pos += 1;
                match self.decoder.push::<Reply>(b) {
                    None => {}
                    Some(Ok(Reply::Telemetry(t))) if telemetry_aside => self.telemetry.push(t),
                    Some(Ok(r)) => return Ok(r),
                    Some(Err(e)) => return Err(Error::Device(e)),
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(Error::Timeout {
                    timeout_ms: self.timeout.as_millis(),
                    context: context.into(),
                });
            }
            self.stream
                .set_read_timeout(Some(left))
                .map_err(io("socket timeout"))?;
            self.buf.resize(4096, 0);
            match self.stream.read(&mut self.buf) {
                Ok(0) => {
                    self.buf.clear();
                    self.pos = 0;
                    return Err(Error::Io {
                        context: format!("UART socket closed {context}"),
                        source: std::io::ErrorKind::UnexpectedEof.into(),
                    });
                }
                Ok(n) => {
                    self.buf.truncate(n);
                    self.pos = 0;
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    self.buf.clear();
                    self.pos = 0;
                }
                Err(e) => return Err(io(format!("reading the UART socket {context}"))(e)),
            }
        }
    }
}

//! Host driver for the piezogrip gripper: a [`Gripper`] client over the device link
//! (`piezogrip-link` frames) on a TCP socket or a serial port, with the action semantics of ROS 2's
//! `control_msgs/action/GripperCommand`.
//!
//! Read this first. [`Gripper::connect`] opens the transport ([`Endpoint`]: `tcp:HOST:PORT` or
//! `serial:/dev/ttyACM0`), starts one reader thread that decodes every frame the device sends and
//! sorts it — answers to requests, [`Reply::Status`] (polled or pushed), telemetry — and asks the
//! device for its status. Every request waits at most [`Options::timeout`] for its answer; a
//! closed link, an I/O error or a corrupted answer stream is an [`Error`] the caller sees at its
//! next call, never a hang.
//!
//! **Action.** [`Gripper::grasp`] sends the goal (the firmware closes at the approach duty until
//! the PVDF film sees contact, then regulates the *measured* force to `max_effort`) and returns a
//! [`GraspHandle`]: [`GraspHandle::feedback`] (gap, measured force, force rate, phase),
//! [`GraspHandle::wait`] for the [`GraspResult`] (`reached_goal`, `stalled`, the force achieved,
//! the time to contact and to force, from the device's own clock), [`GraspHandle::cancel`]. While
//! a handle waits it polls the status (every [`Options::poll`]), which is also the device's
//! heartbeat; with [`Options::watchdog`] the device stops the motor when the heartbeats stop
//! ([`piezogrip_link::Command::Watchdog`]), and a background thread sends them while the
//! [`Gripper`] lives.
//!
//! **Width.** The device has no jaw encoder: it cannot servo to a width. `width` is kept for the
//! GripperCommand goal's `position` and checked against the gap the device reports when it can
//! measure one (a virtual gripper does); a grasp always closes until contact.
#![forbid(unsafe_code)]

use piezogrip_firmware::{ADDER_VOLTS_PER_NEWTON, Fault, RATE_SENSOR_SLOPE};
use piezogrip_link::{
    Command, CommandKind, Decoder, DeviceStatus, GraspPhase, LinkError, MAX_ENCODED, Refusal,
    Reply, Telemetry, encode,
};
use serde::Serialize;
use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The driver's errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// An endpoint that is neither `tcp:HOST:PORT` nor `serial:PATH[@BAUD]`.
    #[error("bad endpoint {given:?}: expected tcp:HOST:PORT or serial:PATH[@BAUD]")]
    Endpoint {
        /// What was given.
        given: String,
    },
    /// An argument out of range.
    #[error("invalid {name} = {value}: expected {expected}")]
    InvalidArgument {
        /// Which argument.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// Opening or using the transport failed.
    #[error("{context}: {message}")]
    Io {
        /// What was being done.
        context: &'static str,
        /// The operating system's message.
        message: String,
    },
    /// The link closed (the device or server went away).
    #[error("link closed: {0}")]
    Closed(String),
    /// No answer in time.
    #[error("no answer to {what} within {after:?}")]
    Timeout {
        /// What was awaited.
        what: &'static str,
        /// How long.
        after: Duration,
    },
    /// The device refused a command or could not read a frame.
    #[error("device: {0}")]
    Device(LinkError),
    /// The device has a fault latched.
    #[error("device fault {code} ({description}){}", if *link_lost { ", link lost: the watchdog stopped the motor" } else { "" })]
    Fault {
        /// The fault code.
        code: u8,
        /// What it means.
        description: &'static str,
        /// Whether the link-loss watchdog tripped it.
        link_lost: bool,
    },
    /// The device answered with something else than the request calls for.
    #[error("unexpected answer {got} to {to}")]
    Unexpected {
        /// What came.
        got: String,
        /// To what.
        to: &'static str,
    },
}

/// Result alias.
pub type Result<T, E = Error> = core::result::Result<T, E>;

fn io(context: &'static str) -> impl FnOnce(std::io::Error) -> Error {
    move |e| Error::Io {
        context,
        message: e.to_string(),
    }
}

/// Where the gripper is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// A TCP socket (a virtual gripper, or a serial-to-TCP bridge).
    Tcp(String),
    /// A serial port and its baud rate.
    Serial {
        /// Device path.
        path: String,
        /// Baud rate (default 921600).
        baud: u32,
    },
}

impl Endpoint {
    /// Parses `tcp:HOST:PORT` or `serial:PATH[@BAUD]`.
    pub fn parse(s: &str) -> Result<Self> {
        let bad = || Error::Endpoint { given: s.into() };
        if let Some(rest) = s.strip_prefix("tcp:") {
            if rest
                .rsplit_once(':')
                .is_none_or(|(h, p)| h.is_empty() || p.parse::<u16>().is_err())
            {
                return Err(bad());
            }
            Ok(Self::Tcp(rest.into()))
        } else if let Some(rest) = s.strip_prefix("serial:") {
            let (path, baud) = match rest.split_once('@') {
                Some((p, b)) => (p, b.parse::<u32>().map_err(|_| bad())?),
                None => (rest, 921_600),
            };
            if path.is_empty() || baud == 0 {
                return Err(bad());
            }
            Ok(Self::Serial {
                path: path.into(),
                baud,
            })
        } else {
            Err(bad())
        }
    }
}

/// Connection options.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Longest wait for any answer, and the transport's write timeout. Default 1 s.
    pub timeout: Duration,
    /// Status polling period while a [`GraspHandle`] waits. Default 20 ms.
    pub poll: Duration,
    /// Arm the device's link-loss watchdog with this timeout and send heartbeats at a quarter of
    /// it. Default `None`.
    pub watchdog: Option<Duration>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(1),
            poll: Duration::from_millis(20),
            watchdog: None,
        }
    }
}

trait Transport: Read + Write + Send {}
impl<T: Read + Write + Send> Transport for T {}

#[derive(Default)]
struct State {
    /// Answers in arrival order, each with the number of statuses received before it.
    answers: VecDeque<(Reply, u64)>,
    status: Option<DeviceStatus>,
    status_seq: u64,
    /// The last [`HISTORY`] statuses with their sequence numbers.
    history: VecDeque<(u64, DeviceStatus)>,
    telemetry: Option<Telemetry>,
    closed: Option<String>,
    subscribers: Vec<Sender<Telemetry>>,
}

struct Inner {
    /// `None` once the [`Gripper`] is dropped: the connection closes then, even while a
    /// [`GraspHandle`] still holds the rest of this state.
    writer: Mutex<Option<Box<dyn Transport>>>,
    request: Mutex<()>,
    state: Mutex<State>,
    changed: Condvar,
    stop: AtomicBool,
    bad_frames: AtomicU64,
    telemetry_frames: AtomicU64,
    sent_frames: AtomicU64,
    options: Options,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A connected gripper. Dropping it stops its threads (and, if armed, its heartbeats: the
/// device's watchdog then stops the motor).
pub struct Gripper {
    inner: Arc<Inner>,
    threads: Vec<JoinHandle<()>>,
}

/// What a grasp reports while it runs (GripperCommand feedback).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Feedback {
    /// Jaw-to-object gap, m (`None`: the device cannot measure it).
    pub gap: Option<f64>,
    /// Measured force, N.
    pub force: f64,
    /// Force rate from the PVDF film, N/s.
    pub rate: f64,
    /// Sequencer phase.
    pub phase: Option<GraspPhase>,
    /// Device time, µs.
    pub now_us: u64,
}

/// How a grasp ended (GripperCommand result).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspResult {
    /// The measured force settled at the target (every sample within the firmware's tolerance,
    /// 0.1 N, and their mean within 1 % of the target, for its settle time, 50 ms).
    pub reached_goal: bool,
    /// The force could not reach the target in time (or the approach found no object).
    pub stalled: bool,
    /// The goal was cancelled.
    pub canceled: bool,
    /// The requested force, N.
    pub target: f64,
    /// Measured force when the result was read, N.
    pub force: f64,
    /// Gap when the result was read, m, where the device measures it.
    pub gap: Option<f64>,
    /// From the goal's start (the device entering Approach) to the film detecting contact, s.
    pub time_to_contact: Option<f64>,
    /// From the goal's start to `reached_goal` (settled), s.
    pub time_to_force: Option<f64>,
    /// The phase the sequencer ended in.
    pub phase: Option<GraspPhase>,
}

/// Whether the status's phase is a goal in progress ([`GraspPhase::is_active`]; no phase: no).
fn active(p: Option<GraspPhase>) -> bool {
    p.is_some_and(GraspPhase::is_active)
}

/// Force rate in N/s from the film's rate signal (V at the adder): the signal is
/// `RATE_SENSOR_SLOPE` × dF_V/dt at the adder's 22 mV/N (eq. (4)'s low-frequency slope).
pub fn rate_newtons_per_second(rate_signal: f32) -> f64 {
    f64::from(rate_signal) / (f64::from(ADDER_VOLTS_PER_NEWTON) * f64::from(RATE_SENSOR_SLOPE))
}

fn check_fault(st: &DeviceStatus) -> Result<()> {
    match st.fault {
        Some(code) => Err(Error::Fault {
            code,
            description: Fault::from_code(code).map_or("unknown", |f| f.description()),
            link_lost: st.link_lost,
        }),
        None => Ok(()),
    }
}

impl Gripper {
    /// Connects to `endpoint` and reads the device's status.
    pub fn connect(endpoint: &Endpoint, options: Options) -> Result<Self> {
        if options.timeout.is_zero() || options.poll.is_zero() {
            return Err(Error::InvalidArgument {
                name: "timeout",
                value: options.timeout.min(options.poll).as_secs_f64(),
                expected: "> 0 s",
            });
        }
        let (reader, writer): (Box<dyn Transport>, Box<dyn Transport>) = match endpoint {
            Endpoint::Tcp(addr) => {
                let addrs: Vec<_> = addr
                    .to_socket_addrs()
                    .map_err(io("cannot resolve the address"))?
                    .collect();
                let a = addrs.first().ok_or_else(|| Error::Endpoint {
                    given: addr.clone(),
                })?;
                let s =
                    TcpStream::connect_timeout(a, options.timeout).map_err(io("cannot connect"))?;
                let _ = s.set_nodelay(true);
                s.set_read_timeout(Some(Duration::from_millis(20)))
                    .map_err(io("socket"))?;
                s.set_write_timeout(Some(options.timeout))
                    .map_err(io("socket"))?;
                let w = s.try_clone().map_err(io("socket"))?;
                (Box::new(s), Box::new(w))
            }
            Endpoint::Serial { path, baud } => {
                let p = serialport::new(path, *baud)
                    .timeout(Duration::from_millis(20))
                    .open()
                    .map_err(|e| Error::Io {
                        context: "cannot open the serial port",
                        message: e.to_string(),
                    })?;
                let w = p.try_clone().map_err(|e| Error::Io {
                    context: "serial port",
                    message: e.to_string(),
                })?;
                (Box::new(p), Box::new(w))
            }
        };
        Self::over(reader, writer, options)
    }

    fn over(
        reader: Box<dyn Transport>,
        writer: Box<dyn Transport>,
        options: Options,
    ) -> Result<Self> {
        let inner = Arc::new(Inner {
            writer: Mutex::new(Some(writer)),
            request: Mutex::new(()),
            state: Mutex::new(State::default()),
            changed: Condvar::new(),
            stop: AtomicBool::new(false),
            bad_frames: AtomicU64::new(0),
            telemetry_frames: AtomicU64::new(0),
            sent_frames: AtomicU64::new(0),
            options: options.clone(),
        });
        let mut threads = Vec::new();
        {
            let inner = inner.clone();
            threads.push(std::thread::spawn(move || read_loop(reader, &inner)));
        }
        let g = Self { inner, threads };
        if let Some(w) = options.watchdog {
            let us = u32::try_from(w.as_micros()).unwrap_or(u32::MAX).max(1);
            g.ack(Command::Watchdog { timeout_us: us })?;
            let inner = g.inner.clone();
            let every = (w / 4).max(Duration::from_millis(1));
            let mut g = g;
            g.threads.push(std::thread::spawn(move || {
                while !inner.stop.load(Ordering::SeqCst) {
                    std::thread::sleep(every);
                    if send(&inner, &Command::Status).is_err() {
                        break;
                    }
                }
            }));
            g.status()?;
            return Ok(g);
        }
        g.status()?;
        Ok(g)
    }

    /// Frames from the device that could not be decoded so far.
    pub fn bad_frames(&self) -> u64 {
        self.inner.bad_frames.load(Ordering::Relaxed)
    }

    /// Telemetry frames received so far.
    pub fn telemetry_frames(&self) -> u64 {
        self.inner.telemetry_frames.load(Ordering::Relaxed)
    }

    /// Frames written to the device so far (requests and heartbeats).
    pub fn sent_frames(&self) -> u64 {
        self.inner.sent_frames.load(Ordering::Relaxed)
    }

    /// Sends `cmd` and waits for its one answer.
    pub fn request(&self, cmd: Command) -> Result<Reply> {
        self.request_seq(cmd).map(|(r, _)| r)
    }

    /// The answer and the number of statuses received before it (so that a goal reads only
    /// the statuses sent after the device accepted it).
    fn request_seq(&self, cmd: Command) -> Result<(Reply, u64)> {
        let _one = lock(&self.inner.request);
        if matches!(cmd, Command::Status) {
            let seq = lock(&self.inner.state).status_seq;
            send(&self.inner, &cmd)?;
            self.wait_for("Status", |s| (s.status_seq > seq).then_some(()))?;
            let s = lock(&self.inner.state);
            let st = s.status.ok_or(Error::Closed("no status".into()))?;
            return Ok((Reply::Status(st), s.status_seq));
        }
        send(&self.inner, &cmd)?;
        self.wait_for(kind_name(cmd.kind()), |s| s.answers.pop_front())
    }

    fn wait_for<T>(
        &self,
        what: &'static str,
        mut f: impl FnMut(&mut State) -> Option<T>,
    ) -> Result<T> {
        let deadline = Instant::now() + self.inner.options.timeout;
        let mut s = lock(&self.inner.state);
        loop {
            if let Some(t) = f(&mut s) {
                return Ok(t);
            }
            if let Some(why) = &s.closed {
                return Err(Error::Closed(why.clone()));
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(Error::Timeout {
                    what,
                    after: self.inner.options.timeout,
                });
            }
            s = self
                .inner
                .changed
                .wait_timeout(s, deadline - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }

    /// Sends `cmd` and expects its acknowledgement.
    pub fn ack(&self, cmd: Command) -> Result<()> {
        self.ack_seq(cmd).map(|_| ())
    }

    fn ack_seq(&self, cmd: Command) -> Result<u64> {
        match self.request_seq(cmd)? {
            (Reply::Ack(k), seq) if k == cmd.kind() => Ok(seq),
            (Reply::Error(e), _) => Err(Error::Device(e)),
            (other, _) => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: kind_name(cmd.kind()),
            }),
        }
    }

    /// The device's status, fresh.
    pub fn status(&self) -> Result<DeviceStatus> {
        match self.request(Command::Status)? {
            Reply::Status(s) => Ok(s),
            other => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: "Status",
            }),
        }
    }

    /// The last status received (polled or pushed), without asking.
    pub fn last_status(&self) -> Option<DeviceStatus> {
        lock(&self.inner.state).status
    }

    /// The latest feedback: force, rate and phase from the last telemetry frame (if telemetry is
    /// on) or else from the last status; the gap from the last status.
    pub fn feedback(&self) -> Feedback {
        feedback_from(&lock(&self.inner.state))
    }

    /// Telemetry after every `every`-th sample (0 stops it), delivered on the returned channel.
    pub fn telemetry(&self, every: u16) -> Result<Receiver<Telemetry>> {
        let (tx, rx) = mpsc::channel();
        lock(&self.inner.state).subscribers.push(tx);
        self.ack(Command::TelemetryRate { every })?;
        Ok(rx)
    }

    /// Clears a latched fault (and `link_lost`).
    pub fn reset_fault(&self) -> Result<()> {
        self.ack(Command::ResetFault)
    }

    /// Starts a grasp: close until contact, then regulate the measured force to `max_effort`
    /// (N, in (0, 25]); `speed` is the approach duty in (0, 1]; `width` (m, ≥ 0) is the goal's
    /// position, kept for the result (see the crate documentation).
    pub fn grasp(&self, width: f64, max_effort: f64, speed: f64) -> Result<GraspHandle> {
        if !(max_effort.is_finite() && max_effort > 0.0 && max_effort <= 25.0) {
            return Err(Error::InvalidArgument {
                name: "max_effort",
                value: max_effort,
                expected: "in (0, 25] N",
            });
        }
        if !(speed.is_finite() && speed > 0.0 && speed <= 1.0) {
            return Err(Error::InvalidArgument {
                name: "speed",
                value: speed,
                expected: "an approach duty in (0, 1]",
            });
        }
        if !(width.is_finite() && width >= 0.0) {
            return Err(Error::InvalidArgument {
                name: "width",
                value: width,
                expected: ">= 0 m",
            });
        }
        let before = self.status()?;
        check_fault(&before)?;
        self.start(
            Command::Grasp {
                force: max_effort as f32,
                approach_duty: speed as f32,
            },
            max_effort,
            before,
        )
    }

    /// Opens the jaws (the firmware opens for its release time: it has no position sensor).
    pub fn release(&self) -> Result<GraspHandle> {
        let before = self.status()?;
        check_fault(&before)?;
        self.start(Command::Release, 0.0, before)
    }

    fn start(&self, cmd: Command, target: f64, before: DeviceStatus) -> Result<GraspHandle> {
        let seq = self.ack_seq(cmd)?;
        Ok(GraspHandle {
            inner: self.inner.clone(),
            target,
            seq,
            transitions: before.transitions,
            start_us: None,
            contact_us: None,
            seen_active: false,
            done: None,
        })
    }
}

fn kind_name(k: CommandKind) -> &'static str {
    match k {
        CommandKind::Configure => "Configure",
        CommandKind::Grasp => "Grasp",
        CommandKind::Release => "Release",
        CommandKind::SetGains => "SetGains",
        CommandKind::SetLimits => "SetLimits",
        CommandKind::Tare => "Tare",
        CommandKind::ResetFault => "ResetFault",
        CommandKind::TelemetryRate => "TelemetryRate",
        CommandKind::SetSetpoint => "SetSetpoint",
        CommandKind::Sample => "Sample",
        CommandKind::Budget => "Budget",
        CommandKind::Watchdog => "Watchdog",
        CommandKind::Status => "Status",
        CommandKind::Stop => "Stop",
        CommandKind::ConfigureSlip => "ConfigureSlip",
        CommandKind::Lift => "Lift",
        CommandKind::Place => "Place",
        CommandKind::Burst => "Burst",
        CommandKind::SlipBudget => "SlipBudget",
        CommandKind::ConfigureSequencer => "ConfigureSequencer",
        CommandKind::ConfigureController => "ConfigureController",
    }
}

impl Drop for Gripper {
    fn drop(&mut self) {
        self.inner.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        // The reader's handle went with its thread; this was the last one: the device sees the
        // connection close now, not when the last GraspHandle goes.
        lock(&self.inner.writer).take();
    }
}

fn send(inner: &Inner, cmd: &Command) -> Result<()> {
    if let Some(why) = &lock(&inner.state).closed {
        return Err(Error::Closed(why.clone()));
    }
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(cmd, &mut buf).map_err(Error::Device)?;
    let mut w = lock(&inner.writer);
    let Some(w) = w.as_mut() else {
        return Err(Error::Closed("the driver was dropped".to_string()));
    };
    w.write_all(&buf[..n])
        .and_then(|()| w.flush())
        .inspect(|()| {
            inner.sent_frames.fetch_add(1, Ordering::Relaxed);
        })
        .map_err(|e| {
            if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) {
                Error::Timeout {
                    what: "sending a frame",
                    after: inner.options.timeout,
                }
            } else {
                Error::Closed(e.to_string())
            }
        })
}

fn read_loop(mut r: Box<dyn Transport>, inner: &Inner) {
    let mut decoder = Decoder::new();
    let mut buf = [0u8; 4096];
    let why = loop {
        if inner.stop.load(Ordering::SeqCst) {
            break "the driver stopped".to_string();
        }
        match r.read(&mut buf) {
            Ok(0) => break "the device closed the connection".to_string(),
            Ok(n) => {
                for &b in &buf[..n] {
                    match decoder.push::<Reply>(b) {
                        None => {}
                        Some(Err(_)) => {
                            inner.bad_frames.fetch_add(1, Ordering::Relaxed);
                        }
                        Some(Ok(reply)) => dispatch(inner, reply),
                    }
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => break e.to_string(),
        }
    };
    let mut s = lock(&inner.state);
    s.closed = Some(why);
    s.subscribers.clear();
    inner.changed.notify_all();
}

/// Statuses kept for goals that read them late.
const HISTORY: usize = 256;

fn dispatch(inner: &Inner, reply: Reply) {
    let mut s = lock(&inner.state);
    match reply {
        Reply::Telemetry(t) => {
            inner.telemetry_frames.fetch_add(1, Ordering::Relaxed);
            s.telemetry = Some(t);
            s.subscribers.retain(|tx| tx.send(t).is_ok());
            // Feedback readers wait on the condition too.
        }
        Reply::Status(st) => {
            s.status = Some(st);
            s.status_seq += 1;
            let q = s.status_seq;
            if s.history.len() == HISTORY {
                s.history.pop_front();
            }
            s.history.push_back((q, st));
        }
        // Sent at boot, unasked.
        Reply::Ready { .. } => return,
        other => {
            let seq = s.status_seq;
            s.answers.push_back((other, seq));
        }
    }
    inner.changed.notify_all();
}

/// A goal in progress. [`GraspHandle::wait`] gives its result; dropping it leaves the goal
/// running on the device.
pub struct GraspHandle {
    inner: Arc<Inner>,
    target: f64,
    seq: u64,
    transitions: u32,
    start_us: Option<u64>,
    contact_us: Option<u64>,
    seen_active: bool,
    done: Option<GraspResult>,
}

impl GraspHandle {
    /// The latest feedback (see [`Gripper::feedback`]).
    pub fn feedback(&self) -> Feedback {
        Gripper::feedback_of(&self.inner)
    }

    /// Takes the statuses received since the last call; the result once the goal has ended.
    /// A latched fault is an error.
    pub fn poll(&mut self) -> Result<Option<GraspResult>> {
        if let Some(r) = self.done {
            return Ok(Some(r));
        }
        // Every status received since the last call, in order (the newest if older ones have
        // left the bounded history), so that no phase is skipped however late the call.
        let news: Vec<DeviceStatus> = {
            let s = lock(&self.inner.state);
            if let Some(why) = &s.closed {
                return Err(Error::Closed(why.clone()));
            }
            let mut v: Vec<DeviceStatus> = s
                .history
                .iter()
                .filter(|(q, _)| *q > self.seq)
                .map(|(_, st)| *st)
                .collect();
            if v.is_empty()
                && s.status_seq > self.seq
                && let Some(st) = s.status
            {
                v.push(st);
            }
            self.seq = s.status_seq;
            v
        };
        for st in news {
            if let Some(r) = self.take(&st)? {
                return Ok(Some(r));
            }
        }
        Ok(None)
    }

    fn take(&mut self, st: &DeviceStatus) -> Result<Option<GraspResult>> {
        let st = *st;
        check_fault(&st)?;
        if active(st.phase) {
            self.seen_active = true;
            if self.start_us.is_none() {
                // The phase's entry time is stamped at its first update; before that, the
                // status's own sample time is the start (one sample period late at most).
                self.start_us = Some(st.since_us.unwrap_or(st.now_us));
            }
        }
        if st.contact_time_us.is_some() {
            self.contact_us = st.contact_time_us;
        }
        let moved = st.transitions != self.transitions;
        if !active(st.phase) && (self.seen_active || moved) {
            let secs = |t: Option<u64>| match (t, self.start_us) {
                (Some(t), Some(s)) if t >= s => Some((t - s) as f64 * 1e-6),
                _ => None,
            };
            let r = GraspResult {
                reached_goal: st.reached_goal,
                stalled: st.stalled,
                canceled: false,
                target: self.target,
                force: f64::from(st.force),
                gap: st.gap.map(f64::from),
                time_to_contact: secs(self.contact_us),
                time_to_force: if st.reached_goal {
                    secs(st.since_us)
                } else {
                    None
                },
                phase: st.phase,
            };
            self.done = Some(r);
            return Ok(Some(r));
        }
        Ok(None)
    }

    /// Waits up to `timeout` for the result, polling the device's status (the heartbeat).
    pub fn wait(&mut self, timeout: Duration) -> Result<GraspResult> {
        self.wait_with(timeout, |_| {})
    }

    /// As [`GraspHandle::wait`], calling `progress` with the feedback at each poll.
    pub fn wait_with(
        &mut self,
        timeout: Duration,
        mut progress: impl FnMut(&Feedback),
    ) -> Result<GraspResult> {
        let deadline = Instant::now() + timeout;
        let poll = self.inner.options.poll;
        let mut next_poll = Instant::now() + poll;
        loop {
            if let Some(r) = self.poll()? {
                return Ok(r);
            }
            progress(&self.feedback());
            let now = Instant::now();
            if now >= deadline {
                return Err(Error::Timeout {
                    what: "the grasp's result",
                    after: timeout,
                });
            }
            if now >= next_poll {
                send(&self.inner, &Command::Status)?;
                next_poll = now + poll;
            }
            let s = lock(&self.inner.state);
            let wake = next_poll.min(deadline);
            let _ = self
                .inner
                .changed
                .wait_timeout(s, wake.saturating_duration_since(Instant::now()))
                .unwrap_or_else(|p| p.into_inner());
        }
    }

    /// Cancels the goal: the motor stops where it is (the device's `Stop`, then `ResetFault`
    /// so that the next goal is accepted); the result is marked `canceled`.
    pub fn cancel(mut self, gripper: &Gripper) -> Result<GraspResult> {
        gripper.ack(Command::Stop)?;
        // The sequencer takes the latched fault at its next sample (Faulted, motor off); only
        // then may the fault be cleared, or it would resume its goal.
        let deadline = Instant::now() + self.inner.options.timeout;
        loop {
            let st = gripper.status()?;
            if st.phase.is_none_or(|p| p == GraspPhase::Faulted) {
                break;
            }
            if Instant::now() >= deadline {
                return Err(Error::Timeout {
                    what: "the device to stop",
                    after: self.inner.options.timeout,
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        gripper.ack(Command::ResetFault)?;
        let st = gripper.status()?;
        let r = GraspResult {
            reached_goal: false,
            stalled: false,
            canceled: true,
            target: self.target,
            force: f64::from(st.force),
            gap: st.gap.map(f64::from),
            time_to_contact: match (self.contact_us.or(st.contact_time_us), self.start_us) {
                (Some(t), Some(s)) if t >= s => Some((t - s) as f64 * 1e-6),
                _ => None,
            },
            time_to_force: None,
            phase: st.phase,
        };
        self.done = Some(r);
        Ok(r)
    }
}

impl Gripper {
    fn feedback_of(inner: &Inner) -> Feedback {
        let s = lock(&inner.state);
        feedback_from(&s)
    }
}

fn feedback_from(s: &State) -> Feedback {
    let st = s.status;
    let gap = st.and_then(|s| s.gap).map(f64::from);
    match (s.telemetry, st) {
        (Some(t), st) if st.is_none_or(|st| t.now_us >= st.now_us) => Feedback {
            gap,
            force: f64::from(t.force),
            rate: rate_newtons_per_second(t.rate),
            phase: t.phase,
            now_us: t.now_us,
        },
        (_, Some(st)) => Feedback {
            gap,
            force: f64::from(st.force),
            rate: f64::NAN,
            phase: st.phase,
            now_us: st.now_us,
        },
        _ => Feedback {
            gap,
            force: f64::NAN,
            rate: f64::NAN,
            phase: None,
            now_us: 0,
        },
    }
}

/// Whether a device error is the virtual gripper's "another client's goal is active".
pub fn is_busy(e: &Error) -> bool {
    matches!(
        e,
        Error::Device(LinkError::Refused {
            reason: Refusal::Busy,
            ..
        })
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;

    #[test]
    fn endpoints_parse_and_bad_ones_are_named() {
        assert_eq!(
            Endpoint::parse("tcp:127.0.0.1:9000"),
            Ok(Endpoint::Tcp("127.0.0.1:9000".into()))
        );
        assert_eq!(
            Endpoint::parse("serial:/dev/ttyACM0@115200"),
            Ok(Endpoint::Serial {
                path: "/dev/ttyACM0".into(),
                baud: 115_200
            })
        );
        for bad in [
            "udp:1:2",
            "tcp:127.0.0.1",
            "tcp::80",
            "serial:",
            "serial:/dev/x@fast",
        ] {
            assert!(
                matches!(Endpoint::parse(bad), Err(Error::Endpoint { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn a_silent_server_is_a_timeout_not_a_hang() {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = l.local_addr().unwrap();
        // Accept and say nothing, keeping the socket open.
        let t = std::thread::spawn(move || {
            let (s, _) = l.accept().unwrap();
            std::thread::sleep(Duration::from_millis(800));
            drop(s);
        });
        let o = Options {
            timeout: Duration::from_millis(200),
            ..Options::default()
        };
        let start = Instant::now();
        let r = Gripper::connect(&Endpoint::Tcp(addr.to_string()), o);
        let waited = start.elapsed();
        assert!(
            matches!(r, Err(Error::Timeout { what: "Status", .. })),
            "{:?}",
            r.err()
        );
        // Bounded by the timeout (generously: a loaded machine), far below the server's 800 ms.
        assert!(waited < Duration::from_millis(700), "{waited:?}");
        t.join().unwrap();
    }

    #[test]
    fn a_server_that_closes_is_a_closed_link() {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = l.local_addr().unwrap();
        let t = std::thread::spawn(move || drop(l.accept().unwrap()));
        let r = Gripper::connect(&Endpoint::Tcp(addr.to_string()), Options::default());
        assert!(matches!(r, Err(Error::Closed(_))), "{:?}", r.err());
        t.join().unwrap();
    }

    #[test]
    fn the_rate_scale_inverts_the_films_slope() {
        // 20 N/s is 2.4·10⁻⁴ V on the R(s) scale (firmware GraspConfig docs).
        let v = 20.0 * 0.022 * (1.0e6 / 1.8e9);
        assert!((rate_newtons_per_second(v as f32) - 20.0).abs() < 1e-3);
    }
}

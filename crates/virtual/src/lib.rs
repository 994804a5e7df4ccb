//! A virtual gripper: the device link served over TCP by the host-built firmware driving the
//! simulated apparatus, so that a robot program can be developed with no hardware.
//!
//! Read this first. [`Server::start`] binds a listener (loopback only unless
//! [`ServerOptions::allow_remote`]) and runs one **device thread** that owns a [`Firmware`] —
//! by default [`piezogrip_link::Device`], the same dispatcher the Cortex-M4F image runs,
//! in-process; [`Server::start_with`] takes another, such as the image itself under QEMU
//! (`piezogrip_pil::QemuFirmware`) — configured in grasp mode with the apparatus's gauge, and a
//! [`piezogrip_plant::Plant`], in lock step: every sample period it hands the plant's readings to
//! [`Firmware::sample`] (as the board's sample timer would), applies the firmware's duty and direction to the plant for the period's integrator
//! steps (`piezogrip_sim::controller::firmware_drive`, as the SIL and PIL adapters do), and sends
//! each client the telemetry it asked for and, whenever the phase, the goal flags, the fault or
//! `link_lost` change, a [`Reply::Status`] carrying the plant's jaw-to-object gap. Clients' frames
//! arrive from one reader thread per connection and are dispatched between samples, in arrival
//! order; each gets exactly one answer, on its own connection only.
//!
//! **Pace.** [`Pace::Realtime`] sleeps to each sample's deadline. [`Pace::Fast`] does not sleep
//! while the motor runs (the simulated clock runs as fast as the host computes it); while the
//! motor is off it waits up to one sample period for a frame, so an idle server does not spin.
//!
//! **Several clients, one gripper.** A grasp or release a client starts is that client's goal
//! until the sequencer leaves its active phases (Approach, Contact, ForceControl, Release, Lift,
//! Place), and an object it grasped stays its own while held (Hold) until it releases it or
//! disconnects (the device keeps holding: dropping the object would be worse); meanwhile
//! another client's `Grasp`, `Release`, `Stop` or `Configure` is refused as [`Refusal::Busy`]. `TelemetryRate` is per client (the server answers it). `Sample` frames are
//! refused as `Busy` (the server samples its own plant).
//!
//! **Faults.** A client that disconnects while it owns the goal in progress (from its
//! acceptance to its result; a held object's re-regulation as it relaxes is not one), or sends
//! nothing for longer than [`ServerOptions::client_timeout`] meanwhile, loses the link: the device stops the
//! motor ([`Firmware::lose_link`], fault `External`, `link_lost` set until `ResetFault`) at the next
//! sample. A firmware that fails ([`Error::Firmware`]) stops the device loop: it is reported by
//! [`Server::failure`] and every client is sent [`Reply::Halted`] and closed, until the server
//! stops. Garbage on a socket is answered frame by frame with `Reply::Error` and counted in
//! [`Stats::bad_frames`]; nothing else changes. Every such event is counted and, with
//! [`ServerOptions::log`], written to stderr as one line.
#![forbid(unsafe_code)]

pub mod accuracy;

use piezogrip_firmware::units::Seconds;
use piezogrip_firmware::{ControllerConfig, Direction, GraspConfig, Law};
use piezogrip_link::{
    Command, CommandKind, ControllerSetup, Decoder, Device, DeviceStatus, GraspPhase, LinkError,
    MAX_ENCODED, Mode, NoMeter, Refusal, Reply, Sample, SequencerSetup, Setup, encode,
};
use piezogrip_plant::{Apparatus, Initial, Plant};
use piezogrip_sim::controller::firmware_drive;
use std::collections::BTreeMap;
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The virtual gripper's errors.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A listen address off the loopback interface without [`ServerOptions::allow_remote`].
    #[error(
        "listen address {0} is not on the loopback interface (127.0.0.1 or ::1); pass the explicit flag to serve beyond this machine"
    )]
    NotLoopback(SocketAddr),
    /// An option out of range.
    #[error("invalid {parameter} = {value}: expected {expected}")]
    InvalidOption {
        /// Which option.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: String,
    },
    /// The firmware refused the configuration.
    #[error("the firmware refused the configuration: {0}")]
    Configure(LinkError),
    /// The plant could not be built.
    #[error("apparatus: {0}")]
    Plant(#[from] piezogrip_plant::Error),
    /// A socket operation failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: &'static str,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The firmware behind the link failed (an emulator that exited, hung or answered off the
    /// protocol); the device loop stops and every client is told [`Reply::Halted`].
    #[error("the firmware stopped answering: {0}")]
    Firmware(String),
    /// The simulated plant diverged (its state is no longer finite).
    #[error("the simulated plant diverged at t = {time} s: {state}")]
    Diverged {
        /// Simulated time, s.
        time: f64,
        /// The plant's state.
        state: String,
    },
}

/// How the simulated clock is paced against the wall clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// One simulated second per wall second.
    Realtime,
    /// As fast as the host computes while the motor runs; real time while it is off.
    Fast,
}

impl Pace {
    /// Parses `realtime` or `fast`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "realtime" => Some(Self::Realtime),
            "fast" => Some(Self::Fast),
            _ => None,
        }
    }
}

/// What the server runs.
#[derive(Debug, Clone)]
pub struct ServerOptions {
    /// The simulated apparatus (its object's stiffness is the object being grasped).
    pub apparatus: Apparatus,
    /// Pacing.
    pub pace: Pace,
    /// Controller sample rate, Hz (its period a whole number of plant steps). Default 1000.
    pub sample_rate: f64,
    /// Initial jaw-to-object gap, m. Default 8 mm (the impact test's).
    pub gap: f64,
    /// Noise seed of the plant.
    pub seed: u64,
    /// A goal owner silent for longer than this (wall time) loses the link. Default 250 ms.
    pub client_timeout: Duration,
    /// Most clients served at once; further connections are closed at once (and counted).
    pub max_clients: usize,
    /// Accept a non-loopback listen address.
    pub allow_remote: bool,
    /// Write one line per connection, disconnection, link loss and bad frame burst to stderr.
    pub log: bool,
    /// The device's controller (a gripper file's `[controller]`); `None`: [`setup_for`] the
    /// apparatus. Its sample period is replaced by `sample_rate`'s.
    pub setup: Option<Setup>,
    /// The rest of the device's controller (a gripper file's `[controller]` beyond [`Setup`]:
    /// filters, rails, output stage, supervisor; [`Command::ConfigureController`]); `None`: the
    /// thesis's.
    pub controller: Option<ControllerSetup>,
    /// The grasp sequencer's settings (a gripper file's `[controller.grasp]`); `None`: the
    /// firmware's defaults.
    pub sequencer: Option<SequencerSetup>,
}

impl ServerOptions {
    /// These options serving a gripper's firmware configuration (a gripper file's
    /// `[controller]`): its whole controller ([`Setup`] and [`ControllerSetup`]), its grasp
    /// sequencer's settings, and `sample_rate` (Hz).
    pub fn with_firmware_config(mut self, sample_rate: f64, config: &GraspConfig) -> Self {
        self.sample_rate = sample_rate;
        self.setup = Some(Setup::from_config(Mode::Grasp, &config.controller));
        self.controller = Some(ControllerSetup::from_config(&config.controller));
        self.sequencer = Some(SequencerSetup::from_config(config));
        self
    }
}

impl Default for ServerOptions {
    fn default() -> Self {
        Self {
            apparatus: Apparatus::rhino_xr1(),
            pace: Pace::Realtime,
            sample_rate: 1000.0,
            gap: 0.008,
            seed: 0,
            client_timeout: Duration::from_millis(250),
            max_clients: 64,
            allow_remote: false,
            log: false,
            setup: None,
            controller: None,
            sequencer: None,
        }
    }
}

/// What the server has seen (every counter since start).
#[derive(Debug, Default)]
pub struct Stats {
    /// Connections accepted.
    pub connections: AtomicU64,
    /// Connections closed (by the client or on an I/O error).
    pub disconnections: AtomicU64,
    /// Connections refused because `max_clients` were connected.
    pub refused_connections: AtomicU64,
    /// Frames decoded and dispatched.
    pub frames: AtomicU64,
    /// Frames rejected (framing, CRC, version, message).
    pub bad_frames: AtomicU64,
    /// Commands refused by the device or the server.
    pub refused: AtomicU64,
    /// Times a client's loss stopped the motor.
    pub link_losses: AtomicU64,
    /// Goals (grasps and releases) finished, by the sequencer leaving its active phases.
    pub goals_finished: AtomicU64,
    /// Telemetry frames sent.
    pub telemetry_sent: AtomicU64,
    /// Frames dropped because a client's send queue was full (it does not read).
    pub dropped: AtomicU64,
    /// Samples run.
    pub samples: AtomicU64,
}

/// A plain copy of [`Stats`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StatsSnapshot {
    /// See [`Stats::connections`].
    pub connections: u64,
    /// See [`Stats::disconnections`].
    pub disconnections: u64,
    /// See [`Stats::refused_connections`].
    pub refused_connections: u64,
    /// See [`Stats::frames`].
    pub frames: u64,
    /// See [`Stats::bad_frames`].
    pub bad_frames: u64,
    /// See [`Stats::refused`].
    pub refused: u64,
    /// See [`Stats::link_losses`].
    pub link_losses: u64,
    /// See [`Stats::goals_finished`].
    pub goals_finished: u64,
    /// See [`Stats::telemetry_sent`].
    pub telemetry_sent: u64,
    /// See [`Stats::dropped`].
    pub dropped: u64,
    /// See [`Stats::samples`].
    pub samples: u64,
}

impl Stats {
    fn snapshot(&self) -> StatsSnapshot {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        StatsSnapshot {
            connections: g(&self.connections),
            disconnections: g(&self.disconnections),
            refused_connections: g(&self.refused_connections),
            frames: g(&self.frames),
            bad_frames: g(&self.bad_frames),
            refused: g(&self.refused),
            link_losses: g(&self.link_losses),
            goals_finished: g(&self.goals_finished),
            telemetry_sent: g(&self.telemetry_sent),
            dropped: g(&self.dropped),
            samples: g(&self.samples),
        }
    }
}

fn bump(a: &AtomicU64) {
    a.fetch_add(1, Ordering::Relaxed);
}

/// What the plant is doing, for tests that compare the link's answers with the physics.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlantView {
    /// Simulated time, s.
    pub time: f64,
    /// The plant's own contact force, N.
    pub force: f64,
    /// Jaw-to-object gap, m (negative: indentation).
    pub gap: f64,
    /// Mean fraction of the last sample period the bridge conducted, [0, 1] (PWM: 0 in a
    /// sample between two pulses even with the motor on).
    pub duty: f64,
    /// The firmware's commanded duty for the last sample period, [0, 1] (0: motor stopped).
    pub command_duty: f64,
    /// When the jaw first touched the object in the present grasp (the plant's contact flag), s.
    pub contact_time: Option<f64>,
    /// Largest contact force since the present grasp was accepted, N.
    pub peak_force: f64,
    /// Simulated time at which the commanded duty last went from running to 0 (a stop, a
    /// cancel, a lost link), s. Latencies measured on it are the device's own, free of the
    /// host's scheduling of the thread that reads this view.
    pub motor_stopped_at: Option<f64>,
}

/// A running virtual gripper. Dropping it stops it.
pub struct Server {
    addr: SocketAddr,
    /// The device loop's event queue, for clients on other streams ([`Server::serve_stream`]).
    events: Mutex<Sender<Event>>,
    next_id: Arc<AtomicU64>,
    stats: Arc<Stats>,
    plant: Arc<Mutex<PlantView>>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
    failure: Arc<Mutex<Option<String>>>,
    log: bool,
}

type ClientId = u64;

enum Event {
    Connected(ClientId, Sender<Vec<u8>>, Arc<AtomicU64>),
    Frame(ClientId, Result<Command, LinkError>),
    Gone(ClientId),
}

/// The device's setup for the apparatus: the firmware's Fig. 1 law at `sample_rate` with the
/// apparatus's gauge, in grasp mode.
pub fn setup_for(apparatus: &Apparatus, sample_rate: f64) -> Setup {
    let mut c = ControllerConfig {
        sample_period: Seconds((1.0 / sample_rate) as f32),
        law: Law::Fig1,
        ..ControllerConfig::thesis_test1()
    };
    c.gauge.bias = piezogrip_firmware::units::Volts(apparatus.gauge.bias as f32);
    c.gauge.sensitivity = apparatus.gauge.sensitivity as f32;
    Setup::from_config(Mode::Grasp, &c)
}

fn is_loopback(a: &SocketAddr) -> bool {
    a.ip().is_loopback()
}

impl Server {
    /// Binds `listen` and starts serving, from the host-built firmware.
    pub fn start(listen: SocketAddr, o: ServerOptions) -> Result<Self, Error> {
        Self::start_with(listen, o, host_firmware())
    }

    /// [`Server::start`] with another firmware behind the link (a fresh, unconfigured one),
    /// e.g. the Cortex-M4F image under QEMU (`piezogrip_pil::QemuFirmware`). The server owns it
    /// from here on and drops it when it stops (for QEMU: the emulator is killed).
    pub fn start_with(
        listen: SocketAddr,
        o: ServerOptions,
        firmware: Box<dyn Firmware>,
    ) -> Result<Self, Error> {
        if !o.allow_remote && !is_loopback(&listen) {
            return Err(Error::NotLoopback(listen));
        }
        o.apparatus.validate()?;
        if o.max_clients == 0 {
            return Err(Error::InvalidOption {
                parameter: "max_clients",
                value: 0.0,
                expected: "at least 1".into(),
            });
        }
        let rig = Rig::configured(
            &o.apparatus,
            o.sample_rate,
            o.gap,
            o.seed,
            firmware,
            o.setup,
            o.controller,
            o.sequencer,
        )?;
        let listener = TcpListener::bind(listen).map_err(|source| Error::Io {
            context: "cannot listen",
            source,
        })?;
        let addr = listener.local_addr().map_err(|source| Error::Io {
            context: "local address",
            source,
        })?;
        listener.set_nonblocking(true).map_err(|source| Error::Io {
            context: "listener",
            source,
        })?;
        let stats = Arc::new(Stats::default());
        let stop = Arc::new(AtomicBool::new(false));
        let view = Arc::new(Mutex::new(PlantView::default()));
        let failure = Arc::new(Mutex::new(None));
        let (tx, rx) = mpsc::channel();
        let next_id = Arc::new(AtomicU64::new(0));
        let log = o.log;
        let mut threads = Vec::new();
        {
            let (tx, stats, stop, o2, ids) = (
                tx.clone(),
                stats.clone(),
                stop.clone(),
                o.clone(),
                next_id.clone(),
            );
            threads.push(std::thread::spawn(move || {
                accept_loop(listener, tx, stats, stop, o2, ids)
            }));
        }
        {
            let (stats, stop, view, failure) =
                (stats.clone(), stop.clone(), view.clone(), failure.clone());
            threads.push(std::thread::spawn(move || {
                let mut d = DeviceLoop {
                    rig,
                    clients: BTreeMap::new(),
                    owner: None,
                    pending: false,
                    in_goal: false,
                    last_status: None,
                    stats,
                    view,
                    o,
                };
                if let Err(e) = d.run(&rx, &stop) {
                    if d.o.log {
                        eprintln!("virtual gripper: stopped: {e}");
                    }
                    *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e.to_string());
                    d.halted(&rx, &stop);
                }
                // The firmware (for QEMU: the emulator process) goes with the loop.
                drop(d);
            }));
        }
        Ok(Self {
            addr,
            events: Mutex::new(tx),
            next_id,
            stats,
            plant: view,
            stop,
            threads,
            failure,
            log,
        })
    }

    /// Serves one more client on a byte stream that is not a TCP connection (a serial port,
    /// e.g. the master end of a pseudo-terminal pair whose other end a driver opens as
    /// `serial:/dev/pts/N`): `reader` and `writer` are two handles of the stream; `reader`
    /// must time out (tens of milliseconds), so that [`Server::shutdown`] is prompt. The client
    /// is served as a TCP one (not counted against `max_clients`); it ends when the stream
    /// reports its end or an error, or when the server stops.
    pub fn serve_stream(
        &mut self,
        reader: Box<dyn Read + Send>,
        writer: Box<dyn Write + Send>,
    ) -> Result<(), Error> {
        let id = self.next_id.fetch_add(1, Ordering::SeqCst) + 1;
        let tx = self
            .events
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone();
        bump(&self.stats.connections);
        let (qtx, qrx) = mpsc::channel::<Vec<u8>>();
        let queued = Arc::new(AtomicU64::new(0));
        if tx.send(Event::Connected(id, qtx, queued.clone())).is_err() {
            return Err(Error::Io {
                context: "serve a stream",
                source: std::io::Error::other("the device loop has stopped"),
            });
        }
        let (stop, stats, log) = (self.stop.clone(), self.stats.clone(), self.log);
        self.threads.push(std::thread::spawn(move || {
            let link = Link {
                reader,
                writer: Some(writer),
                tcp: None,
            };
            serve_client(id, link, (qrx, &queued), &tx, &stop, &stats, log);
            let _ = tx.send(Event::Gone(id));
        }));
        if self.log {
            eprintln!("virtual gripper: client {id} on a stream");
        }
        Ok(())
    }

    /// The address it listens on (the port, when bound to port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The counters.
    pub fn stats(&self) -> StatsSnapshot {
        self.stats.snapshot()
    }

    /// The plant's state after the last sample.
    pub fn plant(&self) -> PlantView {
        *self.plant.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Why the device loop stopped, if it did (a diverged plant, a firmware that is gone).
    pub fn failure(&self) -> Option<String> {
        self.failure
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Stops serving and waits for the threads.
    pub fn shutdown(mut self) {
        self.halt();
    }

    fn halt(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.halt();
    }
}

fn accept_loop(
    listener: TcpListener,
    tx: Sender<Event>,
    stats: Arc<Stats>,
    stop: Arc<AtomicBool>,
    o: ServerOptions,
    ids: Arc<AtomicU64>,
) {
    let live = Arc::new(AtomicU64::new(0));
    let mut readers: Vec<JoinHandle<()>> = Vec::new();
    while !stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, peer)) => {
                if live.load(Ordering::SeqCst) as usize >= o.max_clients {
                    bump(&stats.refused_connections);
                    if o.log {
                        eprintln!("virtual gripper: refused {peer}: {} clients", o.max_clients);
                    }
                    drop(stream);
                    continue;
                }
                let id = ids.fetch_add(1, Ordering::SeqCst) + 1;
                bump(&stats.connections);
                live.fetch_add(1, Ordering::SeqCst);
                if o.log {
                    eprintln!("virtual gripper: client {id} connected from {peer}");
                }
                let _ = stream.set_nodelay(true);
                let _ = stream.set_nonblocking(false);
                let (qtx, qrx) = mpsc::channel::<Vec<u8>>();
                let queued = Arc::new(AtomicU64::new(0));
                if tx.send(Event::Connected(id, qtx, queued.clone())).is_err() {
                    break;
                }
                let (tx, stop, stats, live, log) =
                    (tx.clone(), stop.clone(), stats.clone(), live.clone(), o.log);
                readers.push(std::thread::spawn(move || {
                    let Some(link) = Link::tcp(stream) else {
                        live.fetch_sub(1, Ordering::SeqCst);
                        let _ = tx.send(Event::Gone(id));
                        return;
                    };
                    serve_client(id, link, (qrx, &queued), &tx, &stop, &stats, log);
                    live.fetch_sub(1, Ordering::SeqCst);
                    let _ = tx.send(Event::Gone(id));
                }));
                readers.retain(|r| !r.is_finished());
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    for r in readers {
        let _ = r.join();
    }
}

/// A client's byte stream: two handles, and the socket to shut down at the end (TCP).
struct Link {
    reader: Box<dyn Read + Send>,
    writer: Option<Box<dyn Write + Send>>,
    tcp: Option<TcpStream>,
}

impl Link {
    /// A TCP connection with a 20 ms read timeout and a 2 s write timeout (`None` if the
    /// socket cannot be cloned or configured: the client is then dropped).
    fn tcp(stream: TcpStream) -> Option<Self> {
        stream
            .set_read_timeout(Some(Duration::from_millis(20)))
            .ok()?;
        let w = stream.try_clone().ok()?;
        w.set_write_timeout(Some(Duration::from_secs(2))).ok()?;
        let end = stream.try_clone().ok()?;
        Some(Self {
            reader: Box::new(stream),
            writer: Some(Box::new(w)),
            tcp: Some(end),
        })
    }
}

/// One connection: a writer thread drains the send queue; this thread reads and decodes.
fn serve_client(
    id: ClientId,
    mut link: Link,
    (queue, queued): (Receiver<Vec<u8>>, &Arc<AtomicU64>),
    tx: &Sender<Event>,
    stop: &AtomicBool,
    stats: &Stats,
    log: bool,
) {
    let queued = queued.clone();
    let end = link.tcp.as_ref().and_then(|t| t.try_clone().ok());
    let writer = link.writer.take().map(|mut w| {
        std::thread::spawn(move || {
            while let Ok(bytes) = queue.recv() {
                queued.fetch_sub(1, Ordering::Relaxed);
                if w.write_all(&bytes).and_then(|()| w.flush()).is_err() {
                    break;
                }
            }
            if let Some(t) = end {
                let _ = t.shutdown(std::net::Shutdown::Both);
            }
        })
    });
    let stream = &mut link.reader;
    let mut decoder = Decoder::new();
    let mut buf = [0u8; 1024];
    let mut bad_in_a_row = 0u64;
    'read: while !stop.load(Ordering::SeqCst) {
        match stream.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => {
                for &b in &buf[..n] {
                    if let Some(frame) = decoder.push::<Command>(b) {
                        if frame.is_err() {
                            bump(&stats.bad_frames);
                            bad_in_a_row += 1;
                            if log && bad_in_a_row == 1 {
                                eprintln!("virtual gripper: client {id}: bad frame ({:?})", frame);
                            }
                        } else {
                            if log && bad_in_a_row > 1 {
                                eprintln!(
                                    "virtual gripper: client {id}: {bad_in_a_row} bad frames in a row"
                                );
                            }
                            bad_in_a_row = 0;
                            bump(&stats.frames);
                        }
                        if tx.send(Event::Frame(id, frame)).is_err() {
                            break 'read;
                        }
                    }
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(_) => break,
        }
    }
    bump(&stats.disconnections);
    if log {
        eprintln!("virtual gripper: client {id} disconnected");
    }
    if let Some(t) = &link.tcp {
        let _ = t.shutdown(std::net::Shutdown::Read);
    }
    // The writer ends when the device loop drops the queue's sender (on `Gone`).
    drop(writer);
}

/// Telemetry frames a client may have queued unsent before further ones are dropped (4 s at
/// 1 kHz); answers and status are never dropped.
const TELEMETRY_BACKLOG: u64 = 4096;

struct Client {
    queue: Sender<Vec<u8>>,
    queued: Arc<AtomicU64>,
    telemetry_every: u16,
    heard: Instant,
}

struct DeviceLoop {
    rig: Rig,
    clients: BTreeMap<ClientId, Client>,
    /// The client whose goal is active.
    owner: Option<ClientId>,
    /// The owner's goal was accepted but no sample has run since.
    pending: bool,
    /// The owner's goal (a grasp or release it started) has not had its result yet: the
    /// sequencer has not left its active phases since it was accepted. The silence and
    /// disconnection rules apply while this holds; a held object's re-regulation (Hold →
    /// ForceControl → Hold as the object relaxes) is the device's own, not a goal in progress.
    in_goal: bool,
    last_status: Option<DeviceStatus>,
    stats: Arc<Stats>,
    view: Arc<Mutex<PlantView>>,
    o: ServerOptions,
}

/// The firmware behind the virtual gripper's link: what [`Rig`] hands its commands and samples
/// to. Two implementations: the host-built [`Device`] (in-process, this crate's default) and the
/// Cortex-M4F image under QEMU (`piezogrip_pil::QemuFirmware`, `piezogrip virtual --pil`), which
/// runs the same `Device::handle` behind its UART.
///
/// An `Err` means the firmware is gone (an emulator that exited or hung): the [`Server`] stops
/// its device loop, reports it ([`Server::failure`]) and tells every client [`Reply::Halted`].
pub trait Firmware: Send {
    /// Carries out one command that is not a `Sample`: its answer (and, for a device that
    /// sends one, a second frame).
    fn command(&mut self, cmd: Command) -> Result<(Reply, Option<Reply>), Error>;
    /// One control sample: the drive (or the refusal), and telemetry when due.
    fn sample(&mut self, s: Sample) -> Result<(Reply, Option<Reply>), Error>;
    /// The device's status after the last command or sample. Reading it sends nothing (it is
    /// no heartbeat for the device's watchdog) and costs nothing: the server reads it several
    /// times a sample.
    fn status(&self) -> DeviceStatus;
    /// The link is gone: stop the motor and report `link_lost` ([`Device::lose_link`]), in
    /// effect for the next sample.
    fn lose_link(&mut self) -> Result<(), Error>;
    /// What runs the firmware, for logs.
    fn describe(&self) -> String;
}

/// The host-built firmware, fresh: what [`Server::start`] serves from.
pub fn host_firmware() -> Box<dyn Firmware> {
    Box::new(Device::new())
}

impl Firmware for Device {
    fn command(&mut self, cmd: Command) -> Result<(Reply, Option<Reply>), Error> {
        Ok(Device::command(self, cmd, &mut NoMeter))
    }
    fn sample(&mut self, s: Sample) -> Result<(Reply, Option<Reply>), Error> {
        Ok(Device::sample(self, s, &mut NoMeter))
    }
    fn status(&self) -> DeviceStatus {
        Device::status(self)
    }
    fn lose_link(&mut self) -> Result<(), Error> {
        Device::lose_link(self);
        Ok(())
    }
    fn describe(&self) -> String {
        "the host-built firmware (piezogrip-link's Device, in-process)".into()
    }
}

/// The device and its simulated apparatus in lock step, with no transport: the heart of the
/// [`Server`], and what [`accuracy::simulate`] runs alone (deterministic, in simulated time).
///
/// Every [`Rig::sample`] hands the plant's readings to [`Device::sample`] (as the board's
/// sample timer would), applies the firmware's duty and direction to the plant for the sample
/// period's integrator steps (`piezogrip_sim::controller::firmware_drive`, as the SIL and PIL
/// adapters do) and keeps the plant-side record of the present goal ([`PlantView`]).
pub struct Rig {
    device: Box<dyn Firmware>,
    plant: Plant,
    /// Plant steps per sample.
    every: u64,
    /// Power stage full scale, V.
    full_scale: f64,
    contact_time: Option<f64>,
    peak_force: f64,
    motor_stopped_at: Option<f64>,
    /// The commanded duty of the previous sample, [0, 1].
    last_command_duty: f64,
    /// Mean bridge conduction over the last sample, [0, 1].
    last_duty: f64,
    samples: u64,
}

impl Rig {
    /// The device configured in grasp mode for `apparatus` ([`setup_for`]) at `sample_rate`
    /// (Hz; its period a whole number of plant steps), telemetry after every sample, the jaws
    /// `gap` (m, in (0, 0.1]) from the object, plant noise seeded by `seed`.
    pub fn new(
        apparatus: &Apparatus,
        sample_rate: f64,
        gap: f64,
        seed: u64,
    ) -> Result<Self, Error> {
        Self::with_firmware(apparatus, sample_rate, gap, seed, Box::new(Device::new()))
    }

    /// [`Rig::new`] with another firmware behind the link (a fresh, unconfigured one: the rig
    /// configures it).
    pub fn with_firmware(
        apparatus: &Apparatus,
        sample_rate: f64,
        gap: f64,
        seed: u64,
        device: Box<dyn Firmware>,
    ) -> Result<Self, Error> {
        Self::configured(apparatus, sample_rate, gap, seed, device, None, None, None)
    }

    /// [`Rig::with_firmware`] with the device's controller `setup` (`None`: [`setup_for`] the
    /// apparatus; its sample period replaced by `sample_rate`'s), the rest of its controller
    /// `controller` (filters, rails, output stage, supervisor; `None`: the thesis's, not sent)
    /// and the grasp sequencer's settings (`None`: the firmware's defaults), as a gripper file
    /// gives them: sent as `Configure`, `ConfigureController`, `ConfigureSequencer`. A setting
    /// the firmware refuses is [`Error::Configure`], naming it.
    #[allow(clippy::too_many_arguments)]
    pub fn configured(
        apparatus: &Apparatus,
        sample_rate: f64,
        gap: f64,
        seed: u64,
        mut device: Box<dyn Firmware>,
        setup: Option<Setup>,
        controller: Option<ControllerSetup>,
        sequencer: Option<SequencerSetup>,
    ) -> Result<Self, Error> {
        apparatus.validate()?;
        let every = apparatus
            .steps_per_sample(sample_rate)
            .map_err(|e| match e {
                piezogrip_plant::Error::OutOfRange { allowed, .. } => Error::InvalidOption {
                    parameter: "sample_rate",
                    value: sample_rate,
                    expected: allowed,
                },
                other => other.into(),
            })?;
        if !(gap.is_finite() && gap > 0.0 && gap <= 0.1) {
            return Err(Error::InvalidOption {
                parameter: "gap",
                value: gap,
                expected: "in (0, 0.1] m".into(),
            });
        }
        let plant = Plant::new(apparatus, Initial::Open { gap }, seed)?;
        let setup = match setup {
            Some(s) => Setup {
                mode: Mode::Grasp,
                sample_period: (1.0 / sample_rate) as f32,
                ..s
            },
            None => setup_for(apparatus, sample_rate),
        };
        let mut commands = vec![Command::Configure(setup)];
        commands.extend(controller.map(Command::ConfigureController));
        commands.extend(sequencer.map(Command::ConfigureSequencer));
        for cmd in commands {
            match device.command(cmd)?.0 {
                Reply::Ack(_) => {}
                Reply::Error(e) => return Err(Error::Configure(e)),
                _ => {
                    return Err(Error::Configure(LinkError::Refused {
                        command: cmd.kind(),
                        reason: Refusal::Invalid(255),
                    }));
                }
            }
        }
        device.command(Command::TelemetryRate { every: 1 })?;
        Ok(Self {
            device,
            plant,
            every,
            full_scale: apparatus.power.full_scale,
            contact_time: None,
            peak_force: 0.0,
            motor_stopped_at: None,
            last_command_duty: 0.0,
            last_duty: 0.0,
            samples: 0,
        })
    }

    /// Dispatches one command to the device (a `Sample` frame too: the caller's business).
    /// An accepted `Grasp` starts a new goal's plant record (first touch, peak force).
    /// An `Err` is a firmware that is gone ([`Firmware`]).
    pub fn command(&mut self, cmd: Command) -> Result<Reply, Error> {
        let (reply, _) = self.device.command(cmd)?;
        if matches!(cmd, Command::Grasp { .. }) && matches!(reply, Reply::Ack(_)) {
            self.contact_time = None;
            self.peak_force = 0.0;
        }
        Ok(reply)
    }

    /// The link is gone ([`Firmware::lose_link`]): the motor stops from the next sample on.
    pub fn lose_link(&mut self) -> Result<(), Error> {
        self.device.lose_link()
    }

    /// What runs the firmware ([`Firmware::describe`]).
    pub fn firmware(&self) -> String {
        self.device.describe()
    }

    /// The device's status, with the plant's jaw-to-object gap.
    pub fn status(&self) -> DeviceStatus {
        let mut s = self.device.status();
        s.gap = Some(self.plant.last_readings().gap as f32);
        s
    }

    /// Samples run.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The plant after the last sample.
    pub fn view(&self) -> PlantView {
        let rd = self.plant.last_readings();
        PlantView {
            time: rd.time,
            force: rd.force,
            gap: rd.gap,
            duty: self.last_duty,
            command_duty: self.last_command_duty,
            contact_time: self.contact_time,
            peak_force: self.peak_force,
            motor_stopped_at: self.motor_stopped_at,
        }
    }

    /// One sample period: the device samples the plant's readings, the plant runs the
    /// period's steps under its command. Returns the sample's telemetry, if any; a plant
    /// whose state is no longer finite is [`Error::Diverged`], a firmware that is gone
    /// [`Error::Firmware`].
    pub fn sample(&mut self) -> Result<Option<Reply>, Error> {
        let r = *self.plant.last_readings();
        let now_us = (r.time * 1e6).round() as u64;
        let s = Sample {
            strain_gauge: r.gauge_volts as f32,
            pvdf: Some(r.rate_signal as f32),
            now_us,
        };
        let (reply, telemetry) = self.device.sample(s)?;
        let mut command_duty = 0.0;
        let control = match reply {
            Reply::Drive(d) => {
                command_duty = f64::from(d.duty);
                let dir = if d.close {
                    Direction::Close
                } else {
                    Direction::Open
                };
                firmware_drive(d.duty, dir, self.full_scale)
            }
            // Unconfigured (a client's bad Configure): motor off.
            _ => firmware_drive(0.0, Direction::Open, self.full_scale),
        };
        if command_duty == 0.0 && self.last_command_duty > 0.0 {
            self.motor_stopped_at = Some(r.time);
        }
        self.last_command_duty = command_duty;
        let mut duty = 0.0;
        for _ in 0..self.every {
            let rd = self.plant.step_ref(control);
            duty += rd.duty;
            self.peak_force = self.peak_force.max(rd.force);
            if rd.contact && self.contact_time.is_none() {
                self.contact_time = Some(rd.time);
            }
        }
        self.last_duty = duty / self.every as f64;
        if !self.plant.is_sane() {
            return Err(Error::Diverged {
                time: self.plant.last_readings().time,
                state: self.plant.state_summary(),
            });
        }
        self.samples += 1;
        Ok(telemetry)
    }
}

/// Whether the status's phase is a goal in progress ([`GraspPhase::is_active`]; no phase: no).
fn active(p: Option<GraspPhase>) -> bool {
    p.is_some_and(GraspPhase::is_active)
}

/// The pieces of a status whose change is pushed to every client.
fn key(s: &DeviceStatus) -> (Option<GraspPhase>, bool, bool, Option<u8>, bool, u32) {
    (
        s.phase,
        s.reached_goal,
        s.stalled,
        s.fault,
        s.link_lost,
        s.transitions,
    )
}

impl DeviceLoop {
    fn send(&self, id: ClientId, reply: &Reply) {
        if let Some(c) = self.clients.get(&id) {
            if matches!(reply, Reply::Telemetry(_))
                && c.queued.load(Ordering::Relaxed) >= TELEMETRY_BACKLOG
            {
                bump(&self.stats.dropped);
                return;
            }
            let mut buf = [0u8; MAX_ENCODED];
            if let Ok(n) = encode(reply, &mut buf) {
                c.queued.fetch_add(1, Ordering::Relaxed);
                if c.queue.send(buf[..n].to_vec()).is_err() {
                    c.queued.fetch_sub(1, Ordering::Relaxed);
                }
            }
        }
    }

    fn status(&self) -> DeviceStatus {
        self.rig.status()
    }

    fn lose_link(&mut self, why: &str) -> Result<(), Error> {
        self.rig.lose_link()?;
        bump(&self.stats.link_losses);
        if self.o.log {
            eprintln!("virtual gripper: {why}: motor stopped (link lost)");
        }
        self.owner = None;
        self.pending = false;
        self.in_goal = false;
        Ok(())
    }

    /// Whether the owner's goal is active, or the object it grasped is held.
    fn claimed(&self) -> bool {
        let phase = self.rig.device.status().phase;
        self.pending || active(phase) || (self.owner.is_some() && phase == Some(GraspPhase::Hold))
    }

    fn on_event(&mut self, ev: Event) -> Result<(), Error> {
        match ev {
            Event::Connected(id, queue, queued) => {
                self.clients.insert(
                    id,
                    Client {
                        queue,
                        queued,
                        telemetry_every: 0,
                        heard: Instant::now(),
                    },
                );
            }
            Event::Gone(id) => {
                self.clients.remove(&id);
                if self.owner == Some(id) && self.in_goal {
                    self.lose_link(&format!("client {id} disconnected mid-goal"))?;
                }
                if self.owner == Some(id) {
                    self.owner = None;
                }
            }
            Event::Frame(id, frame) => {
                if let Some(c) = self.clients.get_mut(&id) {
                    c.heard = Instant::now();
                }
                let reply = self.dispatch(id, frame)?;
                if matches!(reply, Reply::Error(LinkError::Refused { .. })) {
                    bump(&self.stats.refused);
                }
                self.send(id, &reply);
            }
        }
        Ok(())
    }

    fn dispatch(
        &mut self,
        id: ClientId,
        frame: Result<Command, LinkError>,
    ) -> Result<Reply, Error> {
        let cmd = match frame {
            Ok(c) => c,
            Err(e) => return Ok(Reply::Error(e)),
        };
        let busy = |kind| {
            Reply::Error(LinkError::Refused {
                command: kind,
                reason: Refusal::Busy,
            })
        };
        match cmd {
            Command::TelemetryRate { every } => {
                if let Some(c) = self.clients.get_mut(&id) {
                    c.telemetry_every = every;
                }
                // Still a heartbeat for the device's own watchdog.
                self.rig.device.command(Command::Status)?;
                Ok(Reply::Ack(CommandKind::TelemetryRate))
            }
            // The rig's own plant feeds the device: a client's samples would fight it.
            Command::Sample(_) | Command::Burst(_) => Ok(busy(cmd.kind())),
            Command::Status => {
                self.rig.device.command(Command::Status)?;
                Ok(Reply::Status(self.status()))
            }
            Command::Grasp { .. } | Command::Release | Command::Stop => {
                if self.claimed() && self.owner.is_some_and(|o| o != id) {
                    return Ok(busy(cmd.kind()));
                }
                let reply = self.rig.command(cmd)?;
                if matches!(reply, Reply::Ack(_)) {
                    if matches!(cmd, Command::Stop) {
                        self.owner = None;
                        self.pending = false;
                        self.in_goal = false;
                    } else {
                        self.owner = Some(id);
                        self.pending = true;
                        self.in_goal = true;
                    }
                }
                Ok(reply)
            }
            Command::Configure(s) => {
                if self.claimed() && self.owner.is_some_and(|o| o != id) {
                    return Ok(busy(CommandKind::Configure));
                }
                let (reply, _) = self.rig.device.command(Command::Configure(s))?;
                self.rig
                    .device
                    .command(Command::TelemetryRate { every: 1 })?;
                self.owner = None;
                self.pending = false;
                self.in_goal = false;
                Ok(reply)
            }
            other => Ok(self.rig.device.command(other)?.0),
        }
    }

    /// After a failure: every client, connected or connecting, is sent [`Reply::Halted`] (the
    /// firmware has stopped; the motor is off) and its connection closed, until the server stops.
    fn halted(&mut self, rx: &Receiver<Event>, stop: &AtomicBool) {
        let tell = |queue: &Sender<Vec<u8>>| {
            let mut buf = [0u8; MAX_ENCODED];
            if let Ok(n) = encode(&Reply::Halted, &mut buf) {
                let _ = queue.send(buf[..n].to_vec());
            }
        };
        // Dropping a client's queue ends its writer, which closes the connection.
        for (_, c) in std::mem::take(&mut self.clients) {
            tell(&c.queue);
        }
        while !stop.load(Ordering::SeqCst) {
            match rx.recv_timeout(Duration::from_millis(20)) {
                Ok(Event::Connected(_, queue, _)) => tell(&queue),
                Ok(Event::Frame(..) | Event::Gone(_)) | Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
        }
    }

    fn run(&mut self, rx: &Receiver<Event>, stop: &AtomicBool) -> Result<(), Error> {
        let period = Duration::from_secs_f64(1.0 / self.o.sample_rate);
        let mut deadline = Instant::now();
        while !stop.load(Ordering::SeqCst) {
            // Frames that arrived since the last sample, in order.
            let motor_on = self.rig.plant.last_readings().duty > 0.0
                || self.pending
                || active(self.rig.device.status().phase);
            if self.o.pace == Pace::Realtime || !motor_on {
                let now = Instant::now();
                if deadline > now {
                    match rx.recv_timeout(deadline - now) {
                        Ok(ev) => {
                            self.on_event(ev)?;
                            continue;
                        }
                        Err(RecvTimeoutError::Timeout) => {}
                        Err(RecvTimeoutError::Disconnected) => return Ok(()),
                    }
                }
                deadline += period;
                // After a stall (a slow host), do not try to catch up more than 50 ms.
                let now = Instant::now();
                if now > deadline + Duration::from_millis(50) {
                    deadline = now;
                }
            } else {
                deadline = Instant::now();
            }
            while let Ok(ev) = rx.try_recv() {
                self.on_event(ev)?;
            }
            if let Some(o) = self.owner
                && self.in_goal
                && self
                    .clients
                    .get(&o)
                    .is_some_and(|c| c.heard.elapsed() > self.o.client_timeout)
            {
                self.lose_link(&format!(
                    "client {o} silent for more than {:?} mid-goal",
                    self.o.client_timeout
                ))?;
            }
            self.sample()?;
        }
        Ok(())
    }

    fn sample(&mut self) -> Result<(), Error> {
        let telemetry = self.rig.sample()?;
        bump(&self.stats.samples);
        let samples = self.rig.samples();
        if let Some(t) = telemetry {
            for (&id, c) in &self.clients {
                if c.telemetry_every > 0 && samples.is_multiple_of(u64::from(c.telemetry_every)) {
                    self.send(id, &t);
                    bump(&self.stats.telemetry_sent);
                }
            }
        }
        let st = self.status();
        if self.last_status.as_ref().map(key) != Some(key(&st)) {
            let ids: Vec<ClientId> = self.clients.keys().copied().collect();
            for id in ids {
                self.send(id, &Reply::Status(st));
            }
            if self.last_status.is_some_and(|p| active(p.phase)) && !active(st.phase) {
                bump(&self.stats.goals_finished);
            }
            self.last_status = Some(st);
        }
        if self.pending {
            self.pending = false;
        } else {
            if !active(st.phase) {
                self.in_goal = false;
            }
            if self.owner.is_some() && !active(st.phase) && st.phase != Some(GraspPhase::Hold) {
                self.owner = None;
            }
        }
        *self.view.lock().unwrap_or_else(|p| p.into_inner()) = self.rig.view();
        Ok(())
    }
}

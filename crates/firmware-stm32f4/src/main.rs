//! The firmware on a gripper's board: a bare-metal image for an STM32F407 at 168 MHz
//! (`stm32f4xx-hal`), built and size-gated by CI but not run there (no board in CI).
//!
//! The unchanged `piezogrip-firmware` (force controller, grasp sequencer, supervisor) runs behind
//! the device link ([`piezogrip_link::Device`]), as on the QEMU image (`firmware-m4`); what
//! differs is where the samples come from. Here the board samples itself: TIM2 interrupts at the
//! sample rate of the last accepted `Configure` (its `sample_period`, rounded to whole µs), the
//! interrupt reads the strain gauge and the PVDF film on ADC1, runs one `update`, and drives the
//! motor through the firmware's embedded-hal [`MotorDriver`] (TIM3 PWM + a direction pin). The
//! host talks to it over USART2 with the same frames as to the QEMU image: commands are answered
//! from the main loop, telemetry is queued by the interrupt at the rate the host chose
//! (`TelemetryRate`) and dropped, not waited for, when the UART cannot keep up. A host's
//! `Sample` frame (processor-in-the-loop readings) is refused with `WrongMode`: this board's
//! readings are its ADCs'.
//!
//! # Pins (STM32F407VG, e.g. an STM32F4DISCOVERY with its 8 MHz crystal)
//!
//! | signal | pin | peripheral (alternate function) | notes |
//! |---|---|---|---|
//! | strain gauge (Fig. 13 output) | PB0 | ADC1_IN8 | 0 … VDDA, bias included; read as volts at the pin |
//! | PVDF film (Fig. 14 buffer) | PB1 | ADC1_IN9 | level-shifted by the front end to VDDA/2; the image subtracts VDDA/2 |
//! | motor PWM (bridge input) | PC6 | TIM3_CH1 (AF2) | 200 Hz, the apparatus's PWM frequency |
//! | direction (bridge half) | PE7 | GPIO push-pull | high = close |
//! | driver enable | PE8 | GPIO push-pull | high once initialised; low on panic |
//! | host link TX | PA2 | USART2_TX (AF7) | 460 800 Bd, 8N1 |
//! | host link RX | PA3 | USART2_RX (AF7) | |
//! | clock | PH0/PH1 | HSE 8 MHz crystal | PLL → SYSCLK = HCLK 168 MHz, APB1 42 MHz, APB2 84 MHz |
//!
//! ADC1 runs at PCLK2/4 = 21 MHz (the datasheet's limit is 36 MHz), 12 bits, 112-cycle
//! sampling: (112 + 12) / 21 MHz ≈ 5.9 µs per channel. Counts become volts as
//! `counts × VDDA / 4095`: the reference is VREF+, tied to VDDA on the board, and VDDA is
//! measured once at start-up by the HAL from the internal reference VREFINT and its factory
//! calibration value (taken at VDDA = 3.3 V).
//!
//! The panic handler puts the PWM compare to 0 and the driver's enable low (raw register writes:
//! the peripherals may be borrowed by the code that panicked), sends `Reply::Halted` if the UART
//! lets it, and halts with interrupts off.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod front;
mod halt;

use core::cell::RefCell;

use cortex_m::interrupt::{free, Mutex};
use cortex_m::peripheral::DWT;
use cortex_m_rt::entry;
use embedded_hal::digital::PinState;
use embedded_hal_nb::serial::{Read, Write};
use heapless::Deque;
use piezogrip_firmware::hal::{ForceSensor, MotorDriver, RateSensor};
use piezogrip_firmware::units::Duty;
use piezogrip_firmware::{Direction, MotorCommand};
use piezogrip_link::{
    encode, Command, CommandKind, Decoder, Device, LinkError, Meter, Refusal, Reply, Sample,
    MAX_ENCODED, VERSION,
};
use stm32f4xx_hal::gpio::{Output, PushPull, PE7};
use stm32f4xx_hal::pac::{self, interrupt, Interrupt, TIM2, TIM3};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config as ClockConfig;
use stm32f4xx_hal::serial::Config as SerialConfig;
use stm32f4xx_hal::timer::{CounterUs, Event, PwmChannel};

use front::Front;

/// The core clock, Hz.
pub const SYSCLK_HZ: u32 = 168_000_000;
/// The motor PWM frequency, Hz: the apparatus's 200 Hz PWM (the plant's power stage).
pub const PWM_HZ: u32 = 200;
/// The host link's baud rate.
pub const BAUD: u32 = 460_800;
/// The shortest sample period the board accepts, µs (10 kHz): two conversions (≈ 12 µs), the
/// update and a telemetry frame fit in it with room for the UART.
pub const MIN_PERIOD_US: u32 = 100;
/// Bytes queued for the UART (telemetry from the interrupt, replies from the main loop).
const TX_QUEUE: usize = 1024;

/// The controller state: everything the device keeps between samples.
const STATE_BYTES: usize = core::mem::size_of::<Device>();
const _: () = assert!(STATE_BYTES <= 1024, "controller state above 1 KiB");

type Pwm = PwmChannel<TIM3, 0>;
type DirectionPin = PE7<Output<PushPull>>;

/// The DWT cycle counter (168 MHz) as the `update` stopwatch: `Budget` replies in core cycles.
struct Cycles {
    start: u32,
}

impl Meter for Cycles {
    fn start(&mut self) {
        self.start = DWT::cycle_count();
    }
    fn stop(&mut self) -> u32 {
        DWT::cycle_count().wrapping_sub(self.start)
    }
}

/// What the sample interrupt and the main loop share (inside a critical section).
struct Board {
    device: Device,
    front: Front,
    motor: MotorDriver<Pwm, DirectionPin>,
    timer: CounterUs<TIM2>,
    meter: Cycles,
    /// The sample period in force, µs (0: not sampling).
    period_us: u32,
    /// The firmware's clock, µs: whole sample periods since the last `Configure`.
    now_us: u64,
    /// Telemetry frames dropped because the UART queue was full.
    dropped: u32,
    tx: Deque<u8, TX_QUEUE>,
}

static BOARD: Mutex<RefCell<Option<Board>>> = Mutex::new(RefCell::new(None));

/// Queues a whole frame, or nothing; `false` when it does not fit.
fn queue(tx: &mut Deque<u8, TX_QUEUE>, reply: &Reply) -> bool {
    let mut buf = [0u8; MAX_ENCODED];
    let Ok(n) = encode(reply, &mut buf) else {
        return true; // cannot happen for the link's replies (MAX_ENCODED bounds them)
    };
    if tx.capacity() - tx.len() < n {
        return false;
    }
    for &b in &buf[..n] {
        let _ = tx.push_back(b);
    }
    true
}

/// The sample period in whole µs, if the board can run it.
fn period_us(sample_period: f32) -> Option<u32> {
    let us = sample_period * 1.0e6 + 0.5;
    (us.is_finite() && us >= MIN_PERIOD_US as f32 && us <= u32::MAX as f32).then_some(us as u32)
}

impl Board {
    /// One control period (the TIM2 interrupt).
    fn sample(&mut self) {
        let _ = self.timer.wait(); // clears the update flag
        if self.period_us == 0 {
            return;
        }
        self.now_us = self.now_us.wrapping_add(u64::from(self.period_us));
        // The front end's errors are `Infallible`: a conversion always completes.
        let Ok(gauge) = self.front.read_strain_gauge();
        let Ok(film) = self.front.read_pvdf();
        let sample = Sample {
            strain_gauge: gauge.0,
            pvdf: Some(film.0),
            now_us: self.now_us,
        };
        let (reply, telemetry) = self.device.sample(sample, &mut self.meter);
        match reply {
            Reply::Drive(d) => {
                let direction = if d.close {
                    Direction::Close
                } else {
                    Direction::Open
                };
                let _ = self.motor.apply(MotorCommand {
                    duty: Duty::clamped(d.duty),
                    direction,
                });
            }
            _ => {
                let _ = self.motor.stop();
            }
        }
        if let Some(t) = telemetry {
            if !queue(&mut self.tx, &t) {
                self.dropped = self.dropped.wrapping_add(1);
            }
        }
    }

    /// One host frame.
    fn command(&mut self, frame: Result<Command, LinkError>) -> (Reply, Option<Reply>) {
        match frame {
            Ok(Command::Sample(_)) => (refused(CommandKind::Sample, Refusal::WrongMode), None),
            // The board samples its own ADC: a host's film burst has no place here either.
            Ok(Command::Burst(_)) => (refused(CommandKind::Burst, Refusal::WrongMode), None),
            Ok(Command::Configure(setup)) => {
                let Some(us) = period_us(setup.sample_period) else {
                    return (refused(CommandKind::Configure, Refusal::Invalid(0)), None);
                };
                let replies = self
                    .device
                    .handle(Ok(Command::Configure(setup)), &mut self.meter);
                if replies.0 == Reply::Ack(CommandKind::Configure) {
                    let _ = self.motor.stop();
                    self.now_us = 0;
                    self.period_us = match self.timer.start(us.micros()) {
                        Ok(()) => us,
                        Err(_) => 0,
                    };
                }
                replies
            }
            other => self.device.handle(other, &mut self.meter),
        }
    }
}

fn refused(command: CommandKind, reason: Refusal) -> Reply {
    Reply::Error(LinkError::Refused { command, reason })
}

#[interrupt]
fn TIM2() {
    free(|cs| {
        if let Some(board) = BOARD.borrow(cs).borrow_mut().as_mut() {
            board.sample();
        }
    });
}

#[entry]
fn main() -> ! {
    let (Some(dp), Some(mut cp)) = (pac::Peripherals::take(), cortex_m::Peripherals::take()) else {
        panic!("peripherals taken twice");
    };
    cp.DCB.enable_trace();
    cp.DWT.enable_cycle_counter();

    let mut rcc = dp.RCC.freeze(
        ClockConfig::hse(8.MHz())
            .sysclk(SYSCLK_HZ.Hz())
            .hclk(SYSCLK_HZ.Hz())
            .pclk1(42.MHz())
            .pclk2(84.MHz()),
    );
    assert!(
        rcc.clocks.sysclk().raw() == SYSCLK_HZ,
        "SYSCLK is not 168 MHz"
    );

    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let gpioc = dp.GPIOC.split(&mut rcc);
    let gpioe = dp.GPIOE.split(&mut rcc);

    // The driver stays disabled until everything below is set up.
    let mut enable = gpioe.pe8.into_push_pull_output();
    enable.set_low();

    let (_, (ch1, ..)) = dp.TIM3.pwm_hz(PWM_HZ.Hz(), &mut rcc);
    let mut pwm = ch1.with(gpioc.pc6);
    pwm.set_duty(0);
    pwm.enable();
    let direction = gpioe.pe7.into_push_pull_output();
    let mut motor = MotorDriver::new(pwm, direction, PinState::High);
    let _ = motor.stop();

    let front = Front::new(dp.ADC1, gpiob.pb0, gpiob.pb1, &mut rcc);

    let Ok(serial) = dp.USART2.serial(
        (gpioa.pa2, gpioa.pa3),
        SerialConfig::default().baudrate(BAUD.bps()),
        &mut rcc,
    ) else {
        panic!("USART2 refused {BAUD} Bd");
    };
    let (mut tx, mut rx) = serial.split();

    let mut timer = dp.TIM2.counter_us(&mut rcc);
    timer.listen(Event::Update);

    let mut board = Board {
        device: Device::new(),
        front,
        motor,
        timer,
        meter: Cycles { start: 0 },
        period_us: 0,
        now_us: 0,
        dropped: 0,
        tx: Deque::new(),
    };
    queue(
        &mut board.tx,
        &Reply::Ready {
            version: VERSION,
            state_bytes: STATE_BYTES as u32,
        },
    );
    free(|cs| BOARD.borrow(cs).replace(Some(board)));
    enable.set_high();
    halt::unmask(Interrupt::TIM2);

    let mut decoder = Decoder::new();
    loop {
        // An overrun or framing error (`Err`) loses bytes: the decoder then reports the broken
        // frame (bad frame or CRC), which the device answers.
        if let Ok(byte) = rx.read() {
            if let Some(frame) = decoder.push::<Command>(byte) {
                let replies = free(|cs| {
                    BOARD
                        .borrow(cs)
                        .borrow_mut()
                        .as_mut()
                        .map(|b| b.command(frame))
                });
                if let Some((reply, extra)) = replies {
                    send(&mut tx, &reply);
                    if let Some(extra) = extra {
                        send(&mut tx, &extra);
                    }
                }
            }
        }
        drain_one(&mut tx);
    }
}

/// Moves one queued byte to the UART if it can take it.
fn drain_one<T: Write<u8>>(tx: &mut T) -> bool {
    free(|cs| {
        let mut board = BOARD.borrow(cs).borrow_mut();
        let Some(board) = board.as_mut() else {
            return false;
        };
        match board.tx.front() {
            Some(&b) if tx.write(b).is_ok() => {
                board.tx.pop_front();
                true
            }
            _ => false,
        }
    })
}

/// Queues a reply; while the queue is full, moves its oldest byte to the UART, waiting for the
/// UART to take it (one character time: the wait is the hardware's, and bounded).
fn send<T: Write<u8>>(tx: &mut T, reply: &Reply) {
    for _ in 0..=TX_QUEUE {
        let (queued, oldest) = free(|cs| {
            let mut board = BOARD.borrow(cs).borrow_mut();
            match board.as_mut() {
                None => (true, None),
                Some(b) => {
                    if queue(&mut b.tx, reply) {
                        (true, None)
                    } else {
                        (false, b.tx.pop_front())
                    }
                }
            }
        });
        if queued {
            return;
        }
        if let Some(byte) = oldest {
            let _ = nb::block!(tx.write(byte));
        }
    }
}

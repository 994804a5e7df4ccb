//! The firmware on its processor: a bare-metal Cortex-M4F image for QEMU's `mps2-an386`.
//!
//! The unchanged `piezogrip-firmware` (force controller, grasp sequencer, supervisor) runs behind
//! the device link ([`piezogrip_link::Device`]) on UART0. The sample clock is the host's: in
//! processor-in-the-loop mode every `Sample` frame is one control period (the host sends them at
//! the configured sample rate of the simulated apparatus, in lock step), and the reply carries the
//! duty and direction for the plant. In grasp mode a `Burst` frame carries the control sample
//! and the film's samples since the last one at the slip detector's rate (10 kHz, ten per 1 kHz
//! sample): the device runs them through the detector, then the sequencer with its verdict.
//! SysTick, clocked by the core, brackets each `update` and, separately, each burst's detector
//! samples; under QEMU `-icount shift=0` one tick is 40 instructions (25 MHz SYSCLK against 1 ns
//! per instruction), which is how the instruction budgets are measured.
//!
//! The panic handler stops the motor: it sends `Reply::Halted` (the emulated board's "motor" is
//! the host's plant, which then applies duty 0) and parks the core.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod uart;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::entry;
use piezogrip_link::{encode, Command, Decoder, Device, Meter, Reply, MAX_ENCODED, VERSION};
use uart::Uart;

/// The controller state: everything the device keeps between samples.
const STATE_BYTES: usize = core::mem::size_of::<Device>();
// The budget, checked when the image is built: the controller state fits in 1 KiB of RAM.
const _: () = assert!(STATE_BYTES <= 1024, "controller state above 1 KiB");

/// SysTick as a stopwatch: a 24-bit down-counter at the core clock.
struct Stopwatch {
    start: u32,
}

impl Meter for Stopwatch {
    fn start(&mut self) {
        self.start = SYST::get_current();
    }
    fn stop(&mut self) -> u32 {
        self.start.wrapping_sub(SYST::get_current()) & 0x00FF_FFFF
    }
}

fn send(uart: &mut Uart, reply: &Reply) {
    let mut buf = [0u8; MAX_ENCODED];
    if let Ok(n) = encode(reply, &mut buf) {
        uart.write_all(&buf[..n]);
    }
}

#[entry]
fn main() -> ! {
    if let Some(mut p) = cortex_m::Peripherals::take() {
        p.SYST.set_clock_source(SystClkSource::Core);
        p.SYST.set_reload(0x00FF_FFFF);
        p.SYST.clear_current();
        p.SYST.enable_counter();
    }
    let mut uart = Uart::new();
    let mut device = Device::new();
    let mut decoder = Decoder::new();
    let mut meter = Stopwatch { start: 0 };
    send(
        &mut uart,
        &Reply::Ready {
            version: VERSION,
            state_bytes: STATE_BYTES as u32,
        },
    );
    loop {
        let byte = uart.read_byte();
        if let Some(frame) = decoder.push::<Command>(byte) {
            let (reply, extra) = device.handle(frame, &mut meter);
            send(&mut uart, &reply);
            if let Some(extra) = extra {
                send(&mut uart, &extra);
            }
        }
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    cortex_m::interrupt::disable();
    // Motor off: the emulated board's drive is the host's plant input, told by this frame.
    let mut uart = Uart::new();
    send(&mut uart, &Reply::Halted);
    loop {
        cortex_m::asm::wfi();
    }
}

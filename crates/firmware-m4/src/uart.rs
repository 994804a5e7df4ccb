//! The MPS2 board's UART0, an Arm CMSDK APB UART at 0x4000_4000 (AN386 §3.x memory map), polled.
//!
//! This module is the image's only `unsafe`: two volatile accesses to the UART's registers, at
//! fixed addresses the board defines. Everything above it is safe Rust.
#![allow(unsafe_code)]

const BASE: usize = 0x4000_4000;
const DATA: usize = BASE;
const STATE: usize = BASE + 0x04;
const CTRL: usize = BASE + 0x08;
const BAUDDIV: usize = BASE + 0x10;
const TX_FULL: u32 = 1 << 0;
const RX_FULL: u32 = 1 << 1;
/// CTRL: TX enable, RX enable, RX interrupt enable.
const CTRL_TX_RX_RXINT: u32 = 0b1011;
/// UART0's RX interrupt is IRQ 0 on the AN385/AN386 boards.
const RX_IRQ_BIT: u32 = 1 << 0;
/// NVIC set-enable and clear-pending registers for IRQs 0–31 (ARMv7-M ARM, B3.4).
const NVIC_ISER0: usize = 0xE000_E100;
const NVIC_ICPR0: usize = 0xE000_E280;

fn read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of the UART's word-aligned registers above; reading has no side
    // effect but popping the RX byte (DATA), which is what the callers want.
    unsafe { core::ptr::read_volatile(addr as *const u32) }
}

fn write(addr: usize, value: u32) {
    // SAFETY: as in `read`; the UART ignores writes to reserved bits.
    unsafe { core::ptr::write_volatile(addr as *mut u32, value) }
}

/// The polled UART.
pub struct Uart(());

impl Uart {
    /// Enables TX and RX. QEMU ignores the baud rate (bytes go at socket speed); a divider of 16,
    /// the smallest the CMSDK UART accepts, is set so that a real AN386 would run too. The RX
    /// interrupt is enabled in the NVIC only to wake the core from `wfi` while it waits for a
    /// byte; with PRIMASK set (interrupts masked) it is never taken, so no handler is needed.
    pub fn new() -> Self {
        cortex_m::interrupt::disable();
        write(BAUDDIV, 16);
        write(CTRL, CTRL_TX_RX_RXINT);
        write(NVIC_ISER0, RX_IRQ_BIT);
        Self(())
    }

    /// Sends `bytes`, waiting while the TX buffer is full.
    pub fn write_all(&mut self, bytes: &[u8]) {
        for &b in bytes {
            while read(STATE) & TX_FULL != 0 {}
            write(DATA, u32::from(b));
        }
    }

    /// The next received byte: sleeps (`wfi`) until it comes. Sleeping rather than polling
    /// leaves QEMU's I/O thread free to deliver the byte at once (a polling vCPU delays it by
    /// milliseconds); a byte arriving between the check and `wfi` leaves the IRQ pending, so
    /// `wfi` returns at once.
    pub fn read_byte(&mut self) -> u8 {
        loop {
            if read(STATE) & RX_FULL != 0 {
                return (read(DATA) & 0xFF) as u8;
            }
            write(NVIC_ICPR0, RX_IRQ_BIT);
            if read(STATE) & RX_FULL == 0 {
                cortex_m::asm::wfi();
            }
        }
    }
}

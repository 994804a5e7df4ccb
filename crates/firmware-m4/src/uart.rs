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
    /// the smallest the CMSDK UART accepts, is set so that a real AN386 would run too.
    pub fn new() -> Self {
        write(BAUDDIV, 16);
        write(CTRL, 0b11);
        Self(())
    }

    /// Sends `bytes`, waiting while the TX buffer is full.
    pub fn write_all(&mut self, bytes: &[u8]) {
        for &b in bytes {
            while read(STATE) & TX_FULL != 0 {}
            write(DATA, u32::from(b));
        }
    }

    /// The next received byte (waits for it).
    pub fn read_byte(&mut self) -> u8 {
        while read(STATE) & RX_FULL == 0 {}
        (read(DATA) & 0xFF) as u8
    }
}

//! The image's only `unsafe`: unmasking the sample interrupt in the NVIC, and the panic handler's
//! raw register writes (the HAL's values may be borrowed by the code that panicked, so the
//! handler cannot reach them; it writes the registers the pin table names directly).
#![allow(unsafe_code)]

use piezogrip_link::{encode, Reply, MAX_ENCODED};
use stm32f4xx_hal::pac::{self, Interrupt};

/// Enables `irq` in the NVIC.
pub fn unmask(irq: Interrupt) {
    // SAFETY: the handler's data (`BOARD`) is initialised before this call and only ever reached
    // inside critical sections, so enabling the interrupt cannot break a critical section.
    unsafe { cortex_m::peripheral::NVIC::unmask(irq) };
}

/// Polls of the UART's TXE flag per byte before the handler gives up sending (≈ 10 character
/// times at 460 800 Bd and 168 MHz): a panic must halt even if the UART is stuck.
const TXE_POLLS: u32 = 40_000;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    cortex_m::interrupt::disable();
    // SAFETY: interrupts are off and nothing runs after this handler; the writes below touch
    // only the PWM compare, the enable pin and the UART's data register.
    let dp = unsafe { pac::Peripherals::steal() };
    // Motor off: PWM compare 0 (TIM3_CH1, PC6), then the driver's enable low (PE8).
    dp.TIM3.ccr1().write(|w| unsafe { w.bits(0) });
    dp.GPIOE.bsrr().write(|w| w.br8().set_bit());
    // Tell the host, as the QEMU image does.
    let mut buf = [0u8; MAX_ENCODED];
    if let Ok(n) = encode(&Reply::Halted, &mut buf) {
        'bytes: for &b in &buf[..n] {
            let mut polls = 0;
            while dp.USART2.sr().read().txe().bit_is_clear() {
                polls += 1;
                if polls > TXE_POLLS {
                    break 'bytes;
                }
            }
            dp.USART2.dr().write(|w| unsafe { w.bits(u16::from(b)) });
        }
    }
    loop {
        cortex_m::asm::wfi();
    }
}

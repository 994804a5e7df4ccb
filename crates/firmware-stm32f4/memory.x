/* STM32F407VG (RM0090's memory map): 1 MiB flash at 0x0800_0000; SRAM1 + SRAM2
   (112 + 16 KiB) contiguous at 0x2000_0000. The 64 KiB CCM RAM at 0x1000_0000 is left unused. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

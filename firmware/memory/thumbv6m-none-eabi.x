/* QEMU microbit (Cortex-M0, nRF51822): 256 KiB flash, 16 KiB SRAM. The weights stay in
   flash; the runners' buffers (under 2 KiB) and the stack are all the RAM used. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 16K
}

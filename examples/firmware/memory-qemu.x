/* QEMU's mps2-an386 (Cortex-M4F) and mps2-an500 (Cortex-M7): 4 MB of code memory (ZBT SSRAM1)
   at 0, where the core fetches its vector table on reset, and 4 MB of data memory (ZBT SSRAM2/3). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}

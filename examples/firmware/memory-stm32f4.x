/* A Cortex-M4F with 512 KB of flash and 128 KB of RAM (an STM32F4-class part). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

/*
 * hal/cortex-m/mps2-an500.ld — memory layout of the primo Cortex-M7 image on
 * ARM's MPS2+ AN500 (the board qemu emulates as -M mps2-an500).
 *
 * AN500 maps 4 MiB of ZBT SSRAM at 0x00000000 (code, vector table at reset:
 * VTOR = 0) and 4 MiB at 0x20000000 (data). The regions below are the
 * firmware's budgets, not the board's sizes: flash 256 KiB and RAM 64 KiB
 * (.data + .bss + stack), so an image that outgrows them fails to link.
 * A port to a real MCU changes the ORIGIN/LENGTH lines (e.g. STM32H7: flash
 * at 0x08000000, DTCM RAM at 0x20000000).
 *
 * The stack takes what .data and .bss leave, at least CM_STACK_MIN bytes; it
 * grows down from the end of RAM. A test program that does not fit the
 * budget (to measure by how much) may link with more:
 * -Wl,--defsym=CM_RAM_LENGTH=128K,--defsym=CM_STACK_MIN=32K. Symbols for hal/cortex-m/startup.c:
 * __data_load (LMA of .data), __data_start/__data_end, __bss_start/__bss_end,
 * __stack_bottom/__stack_top.
 */
MEMORY
{
	FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K
	RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = DEFINED(CM_RAM_LENGTH) ? CM_RAM_LENGTH : 64K
}
CM_STACK_MIN = DEFINED(CM_STACK_MIN) ? CM_STACK_MIN : 16K;

ENTRY(cm_reset_handler)

SECTIONS
{
	.text :
	{
		KEEP(*(.vectors))
		*(.text .text.*)
		*(.rodata .rodata.*)
		KEEP(*(.init))
		KEEP(*(.fini))
		. = ALIGN(8);
	} > FLASH

	.ARM.exidx :
	{
		*(.ARM.exidx* .gnu.linkonce.armexidx.*)
	} > FLASH

	.data : ALIGN(8)
	{
		__data_start = .;
		*(.data .data.*)
		. = ALIGN(8);
		__data_end = .;
	} > RAM AT > FLASH
	__data_load = LOADADDR(.data);

	.bss (NOLOAD) : ALIGN(8)
	{
		__bss_start = .;
		*(.bss .bss.*)
		*(COMMON)
		. = ALIGN(8);
		__bss_end = .;
	} > RAM

	__stack_bottom = __bss_end;
	__stack_top = ORIGIN(RAM) + LENGTH(RAM);
	ASSERT(__stack_top - __stack_bottom >= CM_STACK_MIN,
		"primo: .data + .bss leave less than CM_STACK_MIN of the 64 KiB RAM budget for the stack")

	/DISCARD/ : { *(.ARM.attributes.discard) }
}

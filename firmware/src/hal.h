/* The board: what main.c needs of the ATmega2560 (hal_avr.c). Pin map in docs/firmware.md. */
#ifndef STINGER_HAL_H
#define STINGER_HAL_H

#include <stdint.h>
#include <stddef.h>
#include "fw.h"

/* Pins, timers, UART, ADC, encoders' pin-change interrupts, the hardware watchdog. */
void hal_init(void);
/* Milliseconds since boot (Timer0, 1 kHz). */
uint32_t hal_millis(void);
/* Pops one received byte; 0 when the receive ring is empty. */
uint8_t hal_uart_pop(uint8_t *byte);
/* Free bytes in the transmit ring. */
size_t hal_uart_room(void);
/* Queues bytes for sending, waiting for room (the caller checks hal_uart_room for telemetry). */
void hal_uart_write(const uint8_t *bytes, size_t n);
/* Reads the load cells if all four have a conversion ready (HX711 DOUT low); call often. */
void hal_hx711_poll(uint32_t now_ms);
/* Samples every input into in (encoders, forces, switches, e-stop, driver fault, supply). */
void hal_read_inputs(struct fw_inputs *in, uint32_t now_ms);
/* Drives the PWM, direction and enable pins. */
void hal_write_outputs(const struct fw_outputs *out);
/* Marks the control step on the loop pin (for timing on a scope or in the HIL). */
void hal_loop_pin(uint8_t high);
/* Sleeps (idle: timers, UART and pin changes run on) until an interrupt, unless a byte is
 * waiting or the tick has moved on from last_tick. */
void hal_idle(uint32_t last_tick);
/* Feeds the AVR's hardware watchdog. */
void hal_kick_watchdog(void);
/* MCUSR as it was at the last reset (bit 3 WDRF: the hardware watchdog reset the chip). */
uint8_t hal_reset_flags(void);
#ifdef STINGER_HANG_HOOK
/* Test build only: whether the HIL asks the main loop to hang (PF7 high). */
uint8_t hal_hang_requested(void);
#endif

#endif

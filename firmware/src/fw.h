/* The firmware's rules (docs/serial-protocol.md, "Firmware rules") and its control step, over
 * plain inputs and outputs: no registers, no clock. The HAL (hal_avr.c) feeds it; the host tests
 * (test/test_fw.c) drive it directly. */
#ifndef STINGER_FW_H
#define STINGER_FW_H

#include <stdint.h>
#include <stddef.h>
#include "config.h"
#include "wire.h"

/* Telemetry fault bits (docs/serial-protocol.md). */
#define FAULT_FORCE_SENSOR 0x01u
#define FAULT_DRIVER 0x02u
#define FAULT_SUPPLY_LOW 0x04u
#define FAULT_OVER_FORCE 0x08u
#define FAULT_OVER_TRAVEL 0x10u

/* Status bits. */
#define STATUS_SWITCHES 0x0Fu
#define STATUS_SPINNING 0x10u
#define STATUS_ESTOP 0x20u
#define STATUS_ENABLED 0x40u
#define STATUS_WATCHDOG 0x80u

/* Setpoint flags. */
#define FLAG_DRIVE_LEFT 0x01u
#define FLAG_DRIVE_RIGHT 0x02u
#define FLAG_DRIVE_ALIGN 0x04u
#define FLAG_SPIN 0x08u

/* Replies are at most one frame: COBS of a 64-byte raw frame plus the delimiter. */
#define FW_FRAME_MAX (WIRE_MAX_RAW + 2u)

/* What the sensors read this tick, in protocol units. */
struct fw_inputs {
    /* Encoders: legs and feed 0.01 mm, joints counts (1000/rad), alignment mrad. */
    int32_t enc[ENC_COUNT];
    /* Forces, 0.1 N, compression positive: central, left, right leg, bit. */
    int16_t force[HX711_COUNT];
    /* A cell that has not answered within HX711_STALE_MS. */
    uint8_t force_stale;
    /* Limit switches as status bits 0..3. */
    uint8_t switches;
    uint8_t estop_pressed;
    uint8_t driver_fault;
    uint16_t supply_mv;
};

/* What the drivers get: a signed duty per actuator and the drivers' common enable. */
struct fw_outputs {
    int16_t duty[ACT_COUNT];
    uint8_t drivers_on;
};

/* The last accepted setpoints. */
struct fw_setpoints {
    int16_t leg_velocity[3];
    int32_t side_target[2];
    int16_t drill_align;
    int16_t drill_velocity;
    uint8_t flags;
};

struct fw {
    struct wire_decoder decoder;
    uint16_t tx_seq;
    uint32_t last_valid_ms;
    uint16_t last_command_seq;
    uint16_t bad_frames;
    uint16_t reported_bad_frames;
    uint8_t unknown_type;
    uint8_t have_valid;
    uint8_t enabled;
    uint8_t estop;
    uint8_t watchdog;
    uint8_t streaming;
    uint8_t faults;
    uint32_t next_telemetry_ms;
    uint32_t next_error_ms;
    struct fw_setpoints sp;
    struct fw_inputs in;
    struct fw_outputs out;
};

/* A firmware that has just booted; writes its boot Hello into frame, returns its length. */
size_t fw_boot(struct fw *fw, uint8_t *frame);

/* Error codes (docs/serial-protocol.md): bad frames, an unknown message, a watchdog reset. */
#define ERROR_BAD_FRAMES 1u
#define ERROR_UNKNOWN_MESSAGE 2u
#define ERROR_WATCHDOG_RESET 3u
/* MCUSR's watchdog reset flag (WDRF). */
#define RESET_FLAG_WATCHDOG 0x08u
/* The Error frame that says the hardware watchdog reset the chip (code 3, detail the reset
 * flags), written into frame; 0 when the last reset was not the watchdog's. */
size_t fw_reset_report(struct fw *fw, uint8_t reset_flags, uint8_t *frame);

/* One byte from the agent at now_ms; writes a reply frame (Hello, Ack) into reply and returns
 * its length, 0 when there is none. */
size_t fw_receive(struct fw *fw, uint8_t byte, uint32_t now_ms, uint8_t *reply);

/* The 1 ms control step: the rules, the loops and ramps; fills fw->out. */
void fw_control(struct fw *fw, const struct fw_inputs *in, uint32_t now_ms);

/* The frame due at now_ms, if any (telemetry, or an Error counting bad frames), written into
 * frame when it fits in room bytes; a frame that does not fit is skipped, not delayed. */
size_t fw_due_frame(struct fw *fw, uint32_t now_ms, uint8_t *frame, size_t room);

/* The status byte telemetry would carry now. */
uint8_t fw_status(const struct fw *fw);

#endif

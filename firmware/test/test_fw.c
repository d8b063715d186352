/* Host unit tests of the protocol and safety logic (src/wire.c, src/fw.c): `make test`. */
#include <stdio.h>
#include <string.h>

#include "fw.h"

static int failures;
#define CHECK(c)                                                                \
    do {                                                                        \
        if (!(c)) {                                                             \
            printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #c);                 \
            failures++;                                                         \
        }                                                                       \
    } while (0)

static struct fw fw;
static uint8_t reply[FW_FRAME_MAX];
static struct fw_inputs in;

/* Sends one agent frame; returns the reply's length (its frame is in reply). */
static size_t send(uint8_t type, uint16_t seq, const uint8_t *p, uint8_t len, uint32_t now)
{
    uint8_t buf[FW_FRAME_MAX];
    size_t n = wire_encode(type, seq, p, len, buf), r = 0;
    for (size_t i = 0; i < n; i++) {
        size_t k = fw_receive(&fw, buf[i], now, reply);
        if (k)
            r = k;
    }
    return r;
}

/* Decodes the reply frame (a firmware-to-agent type the firmware's own decoder refuses);
 * returns its type, -1 when it does not decode. */
static int reply_type(size_t n, struct wire_frame *f)
{
    static uint8_t raw[FW_FRAME_MAX];
    if (n < 2 || reply[n - 1] != 0)
        return -1;
    memcpy(raw, reply, n - 1);
    int len = wire_cobs_decode(raw, n - 1);
    if (len < (int)(WIRE_HEADER + WIRE_CRC))
        return -1;
    size_t body = (size_t)len - WIRE_CRC;
    uint32_t crc = (uint32_t)raw[body] | ((uint32_t)raw[body + 1] << 8) |
                   ((uint32_t)raw[body + 2] << 16) | ((uint32_t)raw[body + 3] << 24);
    if (crc != wire_crc32(raw, body) || raw[0] != WIRE_VERSION || raw[4] != body - WIRE_HEADER)
        return -1;
    f->type = raw[1];
    f->seq = wire_get_u16(raw + 2);
    f->len = raw[4];
    f->payload = raw + WIRE_HEADER;
    return f->type;
}

static void setpoints(uint16_t seq, int16_t leg, uint32_t now)
{
    uint8_t p[SETPOINTS_LEN] = {0};
    for (int k = 0; k < 3; k++)
        wire_put_u16(p + 2 * k, (uint16_t)leg);
    send(MSG_SETPOINTS, seq, p, sizeof p, now);
}

static void enable(uint16_t seq, uint8_t on, uint32_t now)
{
    uint8_t p[3] = {7, 0, on};
    send(MSG_ENABLE, seq, p, 3, now);
}

static void boot(void)
{
    fw_boot(&fw, reply);
    memset(&in, 0, sizeof in);
    in.supply_mv = 24000;
    in.enc[ACT_JOINT_L] = in.enc[ACT_JOINT_R] = BOOT_JOINT_COUNT;
    in.enc[ACT_LEG_C] = in.enc[ACT_LEG_L] = in.enc[ACT_LEG_R] = 10000;
}

static void test_crc_and_cobs(void)
{
    CHECK(wire_crc32((const uint8_t *)"123456789", 9) == 0xCBF43926u);
    CHECK(wire_crc32_nibble((const uint8_t *)"123456789", 9) == 0xCBF43926u);
    uint8_t all[256];
    for (int i = 0; i < 256; i++)
        all[i] = (uint8_t)(255 - i);
    CHECK(wire_crc32(all, 256) == wire_crc32_nibble(all, 256));
    uint8_t raw[300], enc[310];
    for (int i = 0; i < 300; i++)
        raw[i] = (uint8_t)(i % 7 == 0 ? 0 : i);
    size_t n = wire_cobs_encode(raw, 300, enc);
    for (size_t i = 0; i < n; i++)
        CHECK(enc[i] != 0);
    CHECK(wire_cobs_decode(enc, n) == 300);
    CHECK(memcmp(enc, raw, 300) == 0);
}

static void test_handshake_and_bad_frames(void)
{
    boot();
    struct wire_frame f;
    size_t n = send(MSG_CONNECT, 0, NULL, 0, 1);
    CHECK(reply_type(n, &f) == MSG_HELLO && f.len == 6 && wire_get_u16(f.payload + 4) == 200);
    /* A flipped bit: dropped, counted, never acted upon. */
    uint8_t buf[FW_FRAME_MAX], p[3] = {1, 0, 1};
    size_t m = wire_encode(MSG_ENABLE, 1, p, 3, buf);
    buf[3] ^= 0x10;
    for (size_t i = 0; i < m; i++)
        CHECK(fw_receive(&fw, buf[i], 2, reply) == 0);
    CHECK(fw.bad_frames == 1 && !fw.enabled);
    /* An oversize chunk is garbage; the next frame is in step again. */
    for (int i = 0; i < 300; i++)
        fw_receive(&fw, 0x55, 3, reply);
    fw_receive(&fw, 0, 3, reply);
    CHECK(fw.bad_frames == 2);
    n = send(MSG_ENABLE, 2, p, 3, 4);
    CHECK(reply_type(n, &f) == MSG_ACK && f.payload[2] == ACK_OK && fw.enabled);
    /* The next due frame reports the bad frames with Error 1. */
    n = fw_due_frame(&fw, 5, reply, 255);
    CHECK(reply_type(n, &f) == MSG_ERROR && f.payload[0] == 1 && wire_get_u16(f.payload + 1) == 2);
}

static void test_watchdog_stops_within_200ms(void)
{
    boot();
    enable(0, 1, 0);
    setpoints(1, 1000, 0);
    uint32_t t;
    for (t = 1; t < 400; t++) {
        fw_control(&fw, &in, t);
        if (fw.out.duty[ACT_LEG_C] == 0 && t > 100)
            break;
    }
    CHECK(t <= WATCHDOG_MS && t >= WATCHDOG_MS - 2);
    CHECK(fw_status(&fw) & STATUS_WATCHDOG);
    /* Heartbeats do not clear it; the next setpoints do. */
    send(MSG_HEARTBEAT, 2, NULL, 0, t);
    fw_control(&fw, &in, t + 1);
    CHECK(fw.watchdog);
    setpoints(3, 1000, t + 1);
    fw_control(&fw, &in, t + 2);
    CHECK(!fw.watchdog && fw.out.duty[ACT_LEG_C] > 0);
}

static void test_estop_latch(void)
{
    boot();
    struct wire_frame f;
    enable(0, 1, 0);
    uint8_t id[2] = {9, 0};
    send(MSG_ESTOP, 1, id, 2, 1);
    setpoints(2, 1000, 2);
    for (uint32_t t = 2; t < 50; t++)
        fw_control(&fw, &in, t);
    CHECK(fw.out.duty[ACT_LEG_C] == 0 && !fw.out.drivers_on);
    size_t n;
    uint8_t p[3] = {3, 0, 1};
    n = send(MSG_ENABLE, 3, p, 3, 50);
    CHECK(reply_type(n, &f) == MSG_ACK && f.payload[2] == ACK_ESTOP);
    /* The button still pressed refuses the clear. */
    in.estop_pressed = 1;
    fw_control(&fw, &in, 51);
    n = send(MSG_CLEAR_ESTOP, 4, id, 2, 52);
    CHECK(reply_type(n, &f) == MSG_ACK && f.payload[2] == ACK_REFUSED && fw.estop);
    in.estop_pressed = 0;
    fw_control(&fw, &in, 53);
    n = send(MSG_CLEAR_ESTOP, 5, id, 2, 54);
    CHECK(reply_type(n, &f) == MSG_ACK && f.payload[2] == ACK_OK && !fw.estop);
    /* Setpoints sent while latched were ignored: nothing moves until new ones come. */
    fw_control(&fw, &in, 55);
    CHECK(fw.out.duty[ACT_LEG_C] == 0);
    setpoints(6, 1000, 56);
    fw_control(&fw, &in, 57);
    CHECK(fw.out.duty[ACT_LEG_C] > 0);
}

static void test_limits_and_ramps(void)
{
    boot();
    enable(0, 1, 0);
    setpoints(1, 5000, 0);
    fw_control(&fw, &in, 1);
    CHECK(fw.out.duty[ACT_LEG_C] == RAMP_PER_MS);
    for (uint32_t t = 2; t < 100; t++)
        fw_control(&fw, &in, t);
    CHECK(fw.out.duty[ACT_LEG_C] == DUTY_MAX);
    /* Over-force on the central leg stops its extension at once, and says so. */
    in.force[0] = LEG_FORCE_LIMIT;
    fw_control(&fw, &in, 100);
    CHECK(fw.out.duty[ACT_LEG_C] == 0 && fw.out.duty[ACT_LEG_L] == DUTY_MAX);
    CHECK(fw.faults & FAULT_OVER_FORCE);
    /* Over-travel on the left leg. */
    in.force[0] = 0;
    in.enc[ACT_LEG_L] = LEG_STROKE;
    fw_control(&fw, &in, 101);
    CHECK(fw.out.duty[ACT_LEG_L] == 0 && (fw.faults & FAULT_OVER_TRAVEL));
    /* A joint on its +90 switch is not driven further up, but may go down. */
    uint8_t p[SETPOINTS_LEN] = {0};
    wire_put_u32(p + 6, 1571);
    p[18] = FLAG_DRIVE_LEFT;
    in.enc[ACT_JOINT_L] = 1000;
    in.switches = 0x02;
    send(MSG_SETPOINTS, 2, p, sizeof p, 102);
    fw_control(&fw, &in, 103);
    CHECK(fw.out.duty[ACT_JOINT_L] == 0);
    wire_put_u32(p + 6, 0);
    send(MSG_SETPOINTS, 3, p, sizeof p, 104);
    fw_control(&fw, &in, 105);
    CHECK(fw.out.duty[ACT_JOINT_L] < 0);
}

static void test_watchdog_reset_is_reported(void)
{
    struct wire_frame f;
    boot();
    /* Power-on (PORF) or external reset (EXTRF): nothing to say. */
    CHECK(fw_reset_report(&fw, 0x01, reply) == 0);
    CHECK(fw_reset_report(&fw, 0x02, reply) == 0);
    size_t n = fw_reset_report(&fw, RESET_FLAG_WATCHDOG, reply);
    CHECK(reply_type(n, &f) == MSG_ERROR);
    CHECK(f.len == 3 && f.payload[0] == ERROR_WATCHDOG_RESET);
    CHECK(wire_get_u16(f.payload + 1) == RESET_FLAG_WATCHDOG);
}

int main(void)
{
    test_watchdog_reset_is_reported();
    test_crc_and_cobs();
    test_handshake_and_bad_frames();
    test_watchdog_stops_within_200ms();
    test_estop_latch();
    test_limits_and_ramps();
    if (failures) {
        printf("%d check(s) failed\n", failures);
        return 1;
    }
    printf("firmware host tests: all passed\n");
    return 0;
}

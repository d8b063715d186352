/* The firmware's rules: session, watchdog, e-stop latch, enable, and the control step (speed
 * loops of the legs and feed, position loops of the joints and alignment, limits, ramps). */
#include "fw.h"

static const struct fw_setpoints STOP = {{0, 0, 0}, {0, 0}, 0, 0, 0};

static size_t emit(struct fw *fw, uint8_t type, const uint8_t *payload, uint8_t len,
                   uint8_t *frame)
{
    size_t n = wire_encode(type, fw->tx_seq, payload, len, frame);
    fw->tx_seq++;
    return n;
}

static size_t hello(struct fw *fw, uint8_t *frame)
{
    uint8_t p[6];
    wire_put_u16(p, FW_VERSION);
    wire_put_u16(p + 2, TELEMETRY_HZ);
    wire_put_u16(p + 4, WATCHDOG_MS);
    return emit(fw, MSG_HELLO, p, sizeof p, frame);
}

static size_t ack(struct fw *fw, uint16_t request_id, uint8_t result, uint8_t *frame)
{
    uint8_t p[3];
    wire_put_u16(p, request_id);
    p[2] = result;
    return emit(fw, MSG_ACK, p, sizeof p, frame);
}

size_t fw_boot(struct fw *fw, uint8_t *frame)
{
    uint8_t *b = (uint8_t *)fw;
    for (size_t i = 0; i < sizeof *fw; i++)
        b[i] = 0;
    wire_decoder_reset(&fw->decoder);
    fw->sp = STOP;
    return hello(fw, frame);
}

size_t fw_reset_report(struct fw *fw, uint8_t reset_flags, uint8_t *frame)
{
    if (!(reset_flags & RESET_FLAG_WATCHDOG))
        return 0;
    uint8_t p[3];
    p[0] = ERROR_WATCHDOG_RESET;
    wire_put_u16(p + 1, reset_flags);
    return emit(fw, MSG_ERROR, p, sizeof p, frame);
}

static void take_setpoints(struct fw *fw, const uint8_t *p)
{
    /* A latched e-stop ignores setpoints: nothing stored moves once it is cleared. */
    fw->watchdog = 0;
    if (fw->estop)
        return;
    for (int k = 0; k < 3; k++)
        fw->sp.leg_velocity[k] = wire_get_i16(p + 2 * k);
    fw->sp.side_target[0] = wire_get_i32(p + 6);
    fw->sp.side_target[1] = wire_get_i32(p + 10);
    fw->sp.drill_align = wire_get_i16(p + 14);
    fw->sp.drill_velocity = wire_get_i16(p + 16);
    fw->sp.flags = p[18];
}

static size_t handle(struct fw *fw, const struct wire_frame *f, uint32_t now_ms, uint8_t *reply)
{
    fw->last_valid_ms = now_ms;
    fw->have_valid = 1;
    fw->last_command_seq = f->seq;
    uint16_t id = f->len >= 2 ? wire_get_u16(f->payload) : 0;
    switch (f->type) {
    case MSG_CONNECT:
        fw->streaming = 1;
        return hello(fw, reply);
    case MSG_SETPOINTS:
        take_setpoints(fw, f->payload);
        return 0;
    case MSG_ENABLE:
        if (f->payload[2] && fw->estop)
            return ack(fw, id, ACK_ESTOP, reply);
        fw->enabled = f->payload[2];
        if (!fw->enabled)
            fw->sp = STOP;
        return ack(fw, id, ACK_OK, reply);
    case MSG_ESTOP:
        fw->estop = 1;
        fw->sp = STOP;
        return ack(fw, id, ACK_OK, reply);
    case MSG_CLEAR_ESTOP:
        /* The e-stop button still pressed keeps the latch whatever the agent says. */
        if (fw->in.estop_pressed)
            return ack(fw, id, ACK_REFUSED, reply);
        fw->estop = 0;
        return ack(fw, id, ACK_OK, reply);
    default: /* Heartbeat: it fed the watchdog above. */
        return 0;
    }
}

size_t fw_receive(struct fw *fw, uint8_t byte, uint32_t now_ms, uint8_t *reply)
{
    struct wire_frame f;
    int r = wire_decoder_push(&fw->decoder, byte, &f);
    if (r < 0)
        return 0;
    if (r != WIRE_OK) {
        fw->bad_frames++;
        if (r == WIRE_ERR_MESSAGE)
            fw->unknown_type = 1;
        return 0;
    }
    return handle(fw, &f, now_ms, reply);
}

static int32_t clamp32(int32_t v, int32_t lo, int32_t hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* Duty per unit of speed in Q16: a multiply and a shift instead of a 32-bit division, which
 * costs the AVR some 600 cycles each. */
#define Q16_DUTY(max_speed) ((int32_t)((((int32_t)DUTY_MAX << 16) + (max_speed)-1) / (max_speed)))

/* Duty for a speed: full duty at the speed whose Q16 factor is q. */
static int16_t speed_duty(int32_t speed, int32_t q)
{
    return (int16_t)clamp32((speed * q) >> 16, -DUTY_MAX, DUTY_MAX);
}

/* A position loop: proportional speed, a creep speed near the target so it arrives, off within
 * the deadband (the worm gear holds). */
static int16_t position_duty(int32_t target, int32_t at, int32_t max_speed, int32_t q)
{
    int32_t err = target - at;
    if (err >= -POSITION_DEADBAND && err <= POSITION_DEADBAND)
        return 0;
    int32_t w = clamp32(JOINT_GAIN * err, -max_speed, max_speed);
    int32_t creep = max_speed >> 5; /* 25 counts/s for the joints */
    if (w > -creep && w < creep)
        w = err > 0 ? creep : -creep;
    int16_t d = speed_duty(w, q);
    return d == 0 ? (err > 0 ? 1 : -1) : d;
}

/* Blocks motion past the ends of travel: returns the duty allowed, flags what was refused. */
static int16_t travel(struct fw *fw, int16_t duty, int32_t at, int32_t lo, int32_t hi)
{
    if ((duty > 0 && at >= hi) || (duty < 0 && at <= lo)) {
        fw->faults |= FAULT_OVER_TRAVEL;
        return 0;
    }
    return duty;
}

/* Moves a duty towards its target: faster only by the ramp, slower or stopped at once. */
static int16_t ramp(int16_t now, int16_t target, int16_t step)
{
    int same_way = (now >= 0 && target >= 0) || (now <= 0 && target <= 0);
    int16_t mag_now = now < 0 ? -now : now;
    int16_t mag_target = target < 0 ? -target : target;
    if (!same_way || mag_target <= mag_now)
        return (!same_way) ? 0 : target;
    int16_t mag = mag_target - mag_now > step ? mag_now + step : mag_target;
    return target < 0 ? -mag : mag;
}

static void targets(struct fw *fw, const struct fw_inputs *in, int16_t *t)
{
    const struct fw_setpoints *sp = &fw->sp;
    for (int k = 0; k < 3; k++) {
        int16_t d = speed_duty(sp->leg_velocity[k], Q16_DUTY(LEG_MAX_SPEED));
        if (d > 0 && in->force[k] >= LEG_FORCE_LIMIT) {
            fw->faults |= FAULT_OVER_FORCE;
            d = 0;
        }
        t[ACT_LEG_C + k] = travel(fw, d, in->enc[ACT_LEG_C + k], 0, LEG_STROKE);
    }
    for (int s = 0; s < 2; s++) {
        int16_t d = 0;
        if (sp->flags & (s == 0 ? FLAG_DRIVE_LEFT : FLAG_DRIVE_RIGHT)) {
            int32_t target = clamp32(sp->side_target[s], JOINT_MIN_COUNT, JOINT_MAX_COUNT);
            d = position_duty(target, in->enc[ACT_JOINT_L + s], JOINT_MAX_SPEED, Q16_DUTY(JOINT_MAX_SPEED));
        }
        /* Switch bits: 0 left -90, 1 left +90, 2 right -90, 3 right +90. */
        uint8_t down = (uint8_t)(1u << (2 * s)), up = (uint8_t)(2u << (2 * s));
        if ((d < 0 && (in->switches & down)) || (d > 0 && (in->switches & up)))
            d = 0;
        t[ACT_JOINT_L + s] = d;
    }
    int16_t feed = speed_duty(sp->drill_velocity, Q16_DUTY(FEED_MAX_SPEED));
    if (feed > 0 && in->force[3] >= BIT_FORCE_LIMIT) {
        fw->faults |= FAULT_OVER_FORCE;
        feed = 0;
    }
    t[ACT_FEED] = travel(fw, feed, in->enc[ACT_FEED], 0, FEED_STROKE);
    int16_t align = 0;
    if (sp->flags & FLAG_DRIVE_ALIGN) {
        int32_t target = clamp32(sp->drill_align, -ALIGN_LIMIT, ALIGN_LIMIT);
        align = position_duty(target, in->enc[ACT_ALIGN], ALIGN_MAX_SPEED, Q16_DUTY(ALIGN_MAX_SPEED));
    }
    t[ACT_ALIGN] = travel(fw, align, in->enc[ACT_ALIGN], -ALIGN_LIMIT - 1, ALIGN_LIMIT + 1);
    t[ACT_SPINDLE] = (sp->flags & FLAG_SPIN) ? DUTY_MAX : 0;
}

void fw_control(struct fw *fw, const struct fw_inputs *in, uint32_t now_ms)
{
    fw->in = *in;
    if (in->estop_pressed) {
        fw->estop = 1;
        fw->sp = STOP;
    }
    if (fw->have_valid && (uint32_t)(now_ms - fw->last_valid_ms) >= WATCHDOG_TRIP_MS &&
        !fw->watchdog) {
        fw->watchdog = 1;
        fw->sp = STOP;
    }
    if (in->force_stale)
        fw->faults |= FAULT_FORCE_SENSOR;
    if (in->driver_fault)
        fw->faults |= FAULT_DRIVER;
    if (in->supply_mv < SUPPLY_LOW_MV)
        fw->faults |= FAULT_SUPPLY_LOW;
    int run = fw->enabled && !fw->estop && !fw->watchdog;
    int16_t t[ACT_COUNT];
    targets(fw, in, t);
    for (int a = 0; a < ACT_COUNT; a++) {
        int16_t step = a == ACT_SPINDLE ? SPINDLE_RAMP_PER_MS : RAMP_PER_MS;
        fw->out.duty[a] = run ? ramp(fw->out.duty[a], t[a], step) : 0;
    }
    fw->out.drivers_on = (uint8_t)run;
}

uint8_t fw_status(const struct fw *fw)
{
    uint8_t s = fw->in.switches & STATUS_SWITCHES;
    if (fw->out.duty[ACT_SPINDLE] >= SPINDLE_SPINNING_DUTY)
        s |= STATUS_SPINNING;
    if (fw->estop)
        s |= STATUS_ESTOP;
    if (fw->enabled)
        s |= STATUS_ENABLED;
    if (fw->watchdog)
        s |= STATUS_WATCHDOG;
    return s;
}

static uint16_t clamp_u16(int32_t v)
{
    return (uint16_t)clamp32(v, 0, 65535);
}

static size_t telemetry(struct fw *fw, uint32_t now_ms, uint8_t *frame)
{
    uint8_t p[TELEMETRY_LEN];
    const struct fw_inputs *in = &fw->in;
    uint8_t *q = wire_put_u32(p, now_ms);
    q = wire_put_u32(q, (uint32_t)in->enc[ACT_JOINT_L]);
    q = wire_put_u32(q, (uint32_t)in->enc[ACT_JOINT_R]);
    for (int k = 0; k < 3; k++)
        q = wire_put_u16(q, clamp_u16(in->enc[ACT_LEG_C + k]));
    for (int k = 0; k < HX711_COUNT; k++)
        q = wire_put_u16(q, (uint16_t)in->force[k]);
    q = wire_put_u16(q, clamp_u16(in->enc[ACT_FEED] / 10));
    q = wire_put_u16(q, (uint16_t)(int16_t)clamp32(in->enc[ACT_ALIGN], -32768, 32767));
    q = wire_put_u16(q, in->supply_mv);
    *q++ = fw_status(fw);
    *q++ = fw->faults;
    wire_put_u16(q, fw->last_command_seq);
    /* Fault bits say what happened since the previous telemetry. */
    fw->faults = 0;
    return emit(fw, MSG_TELEMETRY, p, sizeof p, frame);
}

size_t fw_due_frame(struct fw *fw, uint32_t now_ms, uint8_t *frame, size_t room)
{
    if (fw->bad_frames != fw->reported_bad_frames &&
        (int32_t)(now_ms - fw->next_error_ms) >= 0) {
        if (room < FW_FRAME_MAX)
            return 0;
        uint8_t p[3];
        p[0] = fw->unknown_type ? ERROR_UNKNOWN_MESSAGE : ERROR_BAD_FRAMES;
        wire_put_u16(p + 1, fw->bad_frames);
        fw->reported_bad_frames = fw->bad_frames;
        fw->unknown_type = 0;
        /* At most one Error a second: a noisy line must not crowd out telemetry. */
        fw->next_error_ms = now_ms + 1000u;
        return emit(fw, MSG_ERROR, p, sizeof p, frame);
    }
    if (!fw->streaming || (int32_t)(now_ms - fw->next_telemetry_ms) < 0)
        return 0;
    fw->next_telemetry_ms = now_ms + TELEMETRY_PERIOD_MS;
    /* 36 + 9 bytes raw, one COBS byte and the delimiter. */
    if (room < TELEMETRY_LEN + WIRE_HEADER + WIRE_CRC + 2u)
        return 0;
    return telemetry(fw, now_ms, frame);
}

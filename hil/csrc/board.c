/* The Stinger's board around the ATmega2560 in simavr: the parts the firmware's pins meet.
 * UART0 to byte rings (input fed only while the UART raises XON, so no byte is lost), HX711
 * load cells on port K (clocked by the firmware's PK4), quadrature encoders on ports B and J
 * (stepped by a cycle timer, one edge per encoder at a time), digital and analog inputs, and the
 * motor outputs read from the PWM timers' compare registers and the direction pins. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/avr_adc.h>
#include <simavr/avr_extint.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_irq.h>

#define IN_RING 65536u
#define OUT_RING 65536u
#define CELLS 4
#define ENCODERS 7
/* One encoder edge at most every this many cycles (16 per ms at 16 MHz): the firmware's
 * pin-change interrupt has long finished with the previous one. */
#define ENC_STEP_CYCLES 1000
/* HX711 at its 80 Hz rate: 200000 cycles at 16 MHz. */
#define HX711_PERIOD_CYCLES 200000

/* Data-space addresses of the ATmega2560's registers the outputs are read from. */
#define R_PORTA 0x22
#define R_PORTC 0x28
#define R_PORTG 0x34
static const uint16_t OCR[8] = {0x98, 0x9A, 0x9C, 0xA8, 0xAA, 0xAC, 0x128, 0x12A};
static const uint16_t ICR[8] = {0x96, 0x96, 0x96, 0xA6, 0xA6, 0xA6, 0x126, 0x126};
static const uint16_t TCCRA[8] = {0x90, 0x90, 0x90, 0xA0, 0xA0, 0xA0, 0x120, 0x120};
/* COMnX1:0 bit position per output (A: 6, B: 4, C: 2). */
static const uint8_t COM_SHIFT[8] = {6, 4, 2, 6, 4, 2, 6, 4};

/* Encoders in the firmware's actuator order: port and A pin (B is the next pin). */
static const char ENC_PORT[ENCODERS] = {'B', 'B', 'B', 'J', 'J', 'B', 'J'};
static const uint8_t ENC_PIN[ENCODERS] = {0, 2, 4, 0, 2, 6, 4};
/* Gray sequence, bit 0 = A, bit 1 = B: A leads when the count rises. */
static const uint8_t GRAY[4] = {0, 1, 3, 2};
/* HX711 data pins on port K (clock on PK4). */
static const uint8_t CELL_PIN[CELLS] = {0, 1, 2, 3};

struct cell {
    int32_t value; /* next conversion, 24-bit two's complement */
    int32_t latched;
    uint8_t alive;
    uint8_t ready;
    uint8_t pulses;
};

typedef struct board {
    avr_t *avr;
    uint8_t *in;
    uint32_t in_head, in_tail;
    uint8_t *out;
    uint32_t out_head, out_tail;
    uint32_t out_dropped;
    uint8_t xon;
    struct cell cell[CELLS];
    int32_t enc_at[ENCODERS], enc_target[ENCODERS];
    uint64_t loop_rise, loop_max, loop_total, loop_count;
    uint8_t loop_high;
    avr_irq_t *uart_in;
    avr_io_read_t udr_read;
    void *udr_param;
    uint64_t rx_read, rx_last_cycle;
    /* Pins the board drives, per port letter: which, and their levels. */
    uint8_t ext_mask[26], ext_value[26];
    avr_irq_t *pin_irq[26][8];
    /* The chip reset (its watchdog): the board's parts are put back after the reset. */
    void (*mcu_reset)(struct avr_t *avr);
    uint8_t reset_pending;
    uint32_t resets;
} board_t;

/* The board the UDR0 read hook belongs to (one board per process at a time uses it). */
#define R_UDR0 0xC6

/* Drives an input pin from outside. simavr also needs the level as the port's "external"
 * state: otherwise a write to the port register (a pull-up, the drivers' enable bit on the same
 * port) re-raises every pulled-up input high, as if the e-stop loop or a switch opened. */
static void pin(board_t *b, char port, int bit, int level)
{
    int p = port - 'A';
    uint8_t m = (uint8_t)(1u << bit);
    uint8_t v = level ? (uint8_t)(b->ext_value[p] | m) : (uint8_t)(b->ext_value[p] & ~m);
    if (!(b->ext_mask[p] & m) || v != b->ext_value[p]) {
        b->ext_mask[p] |= m;
        b->ext_value[p] = v;
        avr_ioport_external_t x = {.name = port, .mask = b->ext_mask[p], .value = v};
        avr_ioctl(b->avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(port), &x);
    }
    if (!b->pin_irq[p][bit])
        b->pin_irq[p][bit] = avr_io_getirq(b->avr, AVR_IOCTL_IOPORT_GETIRQ(port), bit);
    avr_raise_irq(b->pin_irq[p][bit], level ? 1 : 0);
}

static void feed_uart(board_t *b)
{
    while (b->xon && b->in_tail != b->in_head) {
        uint8_t byte = b->in[b->in_tail];
        b->in_tail = (b->in_tail + 1) % IN_RING;
        avr_raise_irq(b->uart_in, byte);
    }
}

static void on_uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    board_t *b = param;
    uint32_t next = (b->out_head + 1) % OUT_RING;
    if (next == b->out_tail) {
        b->out_dropped++;
        return;
    }
    b->out[b->out_head] = (uint8_t)value;
    b->out_head = next;
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    board_t *b = param;
    b->xon = 1;
    feed_uart(b);
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    ((board_t *)param)->xon = 0;
}

/* The firmware's HX711 clock: each rising edge shifts out the next bit of every ready cell. */
static void on_hx711_clock(struct avr_irq_t *irq, uint32_t value, void *param)
{
    board_t *b = param;
    if (!value || irq->value == value)
        return;
    for (int i = 0; i < CELLS; i++) {
        struct cell *c = &b->cell[i];
        if (!c->ready)
            continue;
        c->pulses++;
        if (c->pulses <= 24) {
            pin(b, 'K', CELL_PIN[i], (c->latched >> (24 - c->pulses)) & 1);
        } else {
            c->ready = 0;
            c->pulses = 0;
            pin(b, 'K', CELL_PIN[i], 1);
        }
    }
}

static avr_cycle_count_t hx711_convert(struct avr_t *avr, avr_cycle_count_t when, void *param)
{
    (void)avr;
    board_t *b = param;
    for (int i = 0; i < CELLS; i++) {
        struct cell *c = &b->cell[i];
        if (!c->alive || c->pulses != 0)
            continue;
        c->latched = c->value & 0xFFFFFF;
        c->ready = 1;
        pin(b, 'K', CELL_PIN[i], 0);
    }
    return when + HX711_PERIOD_CYCLES;
}

static avr_cycle_count_t encoder_step(struct avr_t *avr, avr_cycle_count_t when, void *param)
{
    (void)avr;
    board_t *b = param;
    for (int i = 0; i < ENCODERS; i++) {
        int32_t d = b->enc_target[i] - b->enc_at[i];
        if (d == 0)
            continue;
        uint8_t before = GRAY[(uint32_t)b->enc_at[i] & 3u];
        b->enc_at[i] += d > 0 ? 1 : -1;
        uint8_t after = GRAY[(uint32_t)b->enc_at[i] & 3u];
        uint8_t changed = before ^ after;
        if (changed & 1)
            pin(b, ENC_PORT[i], ENC_PIN[i], after & 1);
        if (changed & 2)
            pin(b, ENC_PORT[i], ENC_PIN[i] + 1, (after >> 1) & 1);
    }
    return when + ENC_STEP_CYCLES;
}

/* The firmware's loop pin (PG5): how many cycles each control step takes. */
static void on_loop_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
    board_t *b = param;
    if (irq->value == value)
        return;
    if (value) {
        b->loop_rise = b->avr->cycle;
    } else if (b->loop_rise) {
        uint64_t d = b->avr->cycle - b->loop_rise;
        b->loop_total += d;
        b->loop_count++;
        if (d > b->loop_max)
            b->loop_max = d;
    }
}

/* Counts the bytes the firmware reads from UDR0 and when it read the last: the moment the
 * agent's last byte reached the firmware, for the watchdog's 200 ms. */
static uint8_t on_udr_read(struct avr_t *avr, avr_io_addr_t addr, void *param)
{
    board_t *b = param;
    uint8_t v = b->udr_read ? b->udr_read(avr, addr, b->udr_param) : avr->data[addr];
    b->rx_read++;
    b->rx_last_cycle = avr->cycle;
    return v;
}

/* Writes to the PWM timers' control and compare registers (timers 3, 4, 5) only store the
 * value: simavr's timer model schedules every 20 kHz compare match and pin toggle, which with the
 * motors running made the board slower than real time (measured 1.44 s of wall time per AVR
 * second, release build). The board reads each duty from these registers instead
 * (board_outputs), which is what the pins would carry. */
static void store_only(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)param;
    avr->data[addr] = v;
}

static const uint16_t PWM_REGS[] = {0x90, 0x91, 0x98, 0x9A, 0x9C, 0xA0,  0xA1,  0xA8,
                                    0xAA, 0xAC, 0x120, 0x121, 0x128, 0x12A, 0x12C};

/* simavr's default sleep waits in wall time for the cycles slept; the rig paces itself. */
static void no_wall_sleep(struct avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr;
    (void)how_long;
}

/* A reset clears simavr's cycle timers and every I/O register (the pins' input levels too);
 * this runs inside it, the board's own repair after it (board_run_until). */
static void on_mcu_reset(struct avr_t *avr)
{
    board_t *b = avr->custom.data;
    if (b->mcu_reset)
        b->mcu_reset(avr);
    b->reset_pending = 1;
}

/* After a reset: the board's timers again, no repetitive level polling (simavr's reset turns
 * it back on), and every pin the board drives at its level again. */
static void after_reset(board_t *b)
{
    avr_t *avr = b->avr;
    b->reset_pending = 0;
    b->resets++;
    for (uint8_t i = 0; i < 8; i++)
        avr_extint_set_strict_lvl_trig(avr, i, 0);
    avr_cycle_timer_register(avr, HX711_PERIOD_CYCLES, hx711_convert, b);
    avr_cycle_timer_register(avr, ENC_STEP_CYCLES, encoder_step, b);
    for (int i = 0; i < CELLS; i++) {
        b->cell[i].ready = 0;
        b->cell[i].pulses = 0;
        pin(b, 'K', CELL_PIN[i], 1);
    }
    for (int p = 0; p < 26; p++) {
        for (int bit = 0; bit < 8; bit++) {
            avr_irq_t *irq = b->pin_irq[p][bit];
            if (!irq || !(b->ext_mask[p] & (1u << bit)))
                continue;
            uint32_t level = (b->ext_value[p] >> bit) & 1u;
            /* The irq remembers the old level: make it differ so the port hears it again. */
            irq->value = !level;
            avr_raise_irq(irq, level);
        }
    }
}

board_t *board_new(const char *elf_path, uint32_t frequency)
{
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf_path, &fw) != 0)
        return NULL;
    avr_t *avr = avr_make_mcu_by_name("atmega2560");
    if (!avr)
        return NULL;
    avr_init(avr);
    fw.frequency = frequency;
    strcpy(fw.mmcu, "atmega2560");
    avr_load_firmware(avr, &fw);
    avr->frequency = frequency;
    avr->avcc = avr->vcc = avr->aref = 5000;
    avr->log = 0;
    avr->sleep = no_wall_sleep;
    /* The firmware uses no external interrupt; simavr polls a low INT pin every cycle
     * (PE4/PE5 carry the legs' PWM and sit low), which made the board run at 0.15x real time. */
    for (uint8_t i = 0; i < 8; i++)
        avr_extint_set_strict_lvl_trig(avr, i, 0);
    for (size_t i = 0; i < sizeof PWM_REGS / sizeof PWM_REGS[0]; i++) {
        avr->io[AVR_DATA_TO_IO(PWM_REGS[i])].w.c = store_only;
        avr->io[AVR_DATA_TO_IO(PWM_REGS[i])].w.param = NULL;
    }
    board_t *b = calloc(1, sizeof *b);
    b->avr = avr;
    b->mcu_reset = avr->reset;
    avr->custom.data = b;
    avr->reset = on_mcu_reset;
    b->in = malloc(IN_RING);
    b->out = malloc(OUT_RING);
    uint32_t f = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &f);
    f &= ~AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &f);
    b->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_uart_out, b);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                            on_xon, b);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                            on_xoff, b);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('K'), 4), on_hx711_clock,
                            b);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('G'), 5), on_loop_pin, b);
    for (int i = 0; i < CELLS; i++) {
        b->cell[i].alive = 1;
        pin(b, 'K', CELL_PIN[i], 1);
    }
    b->udr_read = avr->io[AVR_DATA_TO_IO(R_UDR0)].r.c;
    b->udr_param = avr->io[AVR_DATA_TO_IO(R_UDR0)].r.param;
    avr->io[AVR_DATA_TO_IO(R_UDR0)].r.c = on_udr_read;
    avr->io[AVR_DATA_TO_IO(R_UDR0)].r.param = b;
    avr_cycle_timer_register(avr, HX711_PERIOD_CYCLES, hx711_convert, b);
    avr_cycle_timer_register(avr, ENC_STEP_CYCLES, encoder_step, b);
    return b;
}

void board_free(board_t *b)
{
    if (!b)
        return;
    avr_terminate(b->avr);
    free(b->in);
    free(b->out);
    free(b);
}

/* Runs until the cycle count reaches `cycle`; returns simavr's cpu state. */
int board_run_until(board_t *b, uint64_t cycle)
{
    int state = b->avr->state;
    while (b->avr->cycle < cycle) {
        state = avr_run(b->avr);
        if (b->reset_pending)
            after_reset(b);
        if (state == cpu_Done || state == cpu_Crashed)
            break;
    }
    feed_uart(b);
    return state;
}

uint64_t board_cycle(const board_t *b) { return b->avr->cycle; }

/* Resets of the chip since the board was made (the watchdog's; power-on not counted). */
uint32_t board_resets(const board_t *b) { return b->resets; }

/* Queues bytes for the firmware's UART; returns how many fitted. */
uint32_t board_uart_push(board_t *b, const uint8_t *bytes, uint32_t n)
{
    uint32_t k = 0;
    for (; k < n; k++) {
        uint32_t next = (b->in_head + 1) % IN_RING;
        if (next == b->in_tail)
            break;
        b->in[b->in_head] = bytes[k];
        b->in_head = next;
    }
    feed_uart(b);
    return k;
}

uint32_t board_uart_pending(const board_t *b)
{
    return (b->in_head + IN_RING - b->in_tail) % IN_RING;
}

/* Takes up to cap bytes the firmware sent. */
uint32_t board_uart_take(board_t *b, uint8_t *out, uint32_t cap)
{
    uint32_t k = 0;
    while (k < cap && b->out_tail != b->out_head) {
        out[k++] = b->out[b->out_tail];
        b->out_tail = (b->out_tail + 1) % OUT_RING;
    }
    return k;
}

/* Every motor output: duty as a fraction of TOP times 10000, signed by its direction pin, zero
 * for a channel not connected to its pin or with the drivers asleep. */
void board_outputs(const board_t *b, int32_t *duty, uint8_t *drivers_on)
{
    const uint8_t *d = b->avr->data;
    *drivers_on = d[R_PORTC] & 1u;
    for (int a = 0; a < 8; a++) {
        uint32_t ocr = d[OCR[a]] | ((uint32_t)d[OCR[a] + 1] << 8);
        uint32_t top = d[ICR[a]] | ((uint32_t)d[ICR[a] + 1] << 8);
        uint8_t com = (d[TCCRA[a]] >> COM_SHIFT[a]) & 3u;
        int32_t v = 0;
        if (com == 2 && top > 0 && *drivers_on)
            v = (int32_t)((ocr > top ? top : ocr) * 10000u / top);
        duty[a] = (d[R_PORTA] >> a) & 1u ? v : -v;
    }
}

void board_set_encoder(board_t *b, int i, int32_t count)
{
    if (i >= 0 && i < ENCODERS)
        b->enc_target[i] = count;
}

/* The encoder's position as the pins show it (it lags its target by the edge rate). */
int32_t board_encoder_at(const board_t *b, int i)
{
    return (i >= 0 && i < ENCODERS) ? b->enc_at[i] : 0;
}

/* Moves the encoder's pins' origin: position `count` is the pins' current state. */
void board_init_encoder(board_t *b, int i, int32_t count)
{
    if (i < 0 || i >= ENCODERS)
        return;
    b->enc_at[i] = b->enc_target[i] = count;
    uint8_t g = GRAY[(uint32_t)count & 3u];
    pin(b, ENC_PORT[i], ENC_PIN[i], g & 1);
    pin(b, ENC_PORT[i], ENC_PIN[i] + 1, (g >> 1) & 1);
}

void board_set_cell(board_t *b, int i, int32_t raw, uint8_t alive)
{
    if (i < 0 || i >= CELLS)
        return;
    b->cell[i].value = raw;
    b->cell[i].alive = alive;
}

void board_set_pin(board_t *b, char port, int bit, int level) { pin(b, port, bit, level); }

void board_set_adc_mv(board_t *b, int channel, uint32_t mv)
{
    avr_raise_irq(avr_io_getirq(b->avr, AVR_IOCTL_ADC_GETIRQ, channel), mv);
}

void board_loop_stats(const board_t *b, uint64_t *max, uint64_t *total, uint64_t *count)
{
    *max = b->loop_max;
    *total = b->loop_total;
    *count = b->loop_count;
}

uint32_t board_uart_out_dropped(const board_t *b) { return b->out_dropped; }

/* Bytes the firmware has read from UDR0, and the cycle of the last read. */
uint64_t board_uart_rx_read(const board_t *b, uint64_t *last_cycle)
{
    *last_cycle = b->rx_last_cycle;
    return b->rx_read;
}

/* One byte of the AVR's data space (registers, RAM), for tests. */
uint8_t board_peek(const board_t *b, uint16_t addr) { return b->avr->data[addr]; }

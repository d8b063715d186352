/* The ATmega2560 board: UART0 by interrupt into rings, Timer0's 1 kHz tick, 20 kHz PWM on
 * timers 3/4/5, quadrature encoders (port B by pin-change interrupt, port J polled at 4 kHz),
 * four HX711 load
 * cells on port K sharing one clock, limit switches, e-stop, driver fault and supply on port C
 * and ADC0, the hardware watchdog. The pin map is in docs/firmware.md. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <util/atomic.h>

#include "hal.h"

#define RX_RING 128u /* powers of two */
#define TX_RING 256u

static volatile uint8_t rx_buf[RX_RING];
static volatile uint8_t rx_head, rx_tail;
static volatile uint8_t tx_buf[TX_RING];
static volatile uint8_t tx_head, tx_tail;
static volatile uint32_t millis;
static volatile int32_t enc[ENC_COUNT];
static uint8_t enc_port_b, enc_port_j;

/* Force readings and when each cell last answered. */
static int16_t force[HX711_COUNT];
static uint32_t force_ms[HX711_COUNT];
static uint16_t supply_mv;

/* Why the chip last reset (MCUSR), kept from before the C runtime clears RAM. */
static uint8_t reset_flags __attribute__((section(".noinit")));

/* A stuck loop must not hold the board: disable the watchdog left on by a reset it caused,
 * before anything else runs; main enables it again. */
void early_wdt_off(void) __attribute__((naked, used, section(".init3")));
void early_wdt_off(void)
{
    reset_flags = MCUSR;
    MCUSR = 0;
    wdt_disable();
}

uint8_t hal_reset_flags(void) { return reset_flags; }

#ifdef STINGER_HANG_HOOK
/* Test build only (build/stinger-hang.elf, never flashed): PF7 (A7) high asks the main loop to
 * hang, so the HIL can show the hardware watchdog resetting it. */
uint8_t hal_hang_requested(void) { return (PINF & _BV(PF7)) != 0; }
#endif

ISR(USART0_RX_vect)
{
    uint8_t b = UDR0;
    uint8_t next = (uint8_t)((rx_head + 1u) & (RX_RING - 1u));
    /* A full ring drops the byte: the frame it belonged to fails its CRC and is counted. */
    if (next != rx_tail) {
        rx_buf[rx_head] = b;
        rx_head = next;
    }
}

ISR(USART0_UDRE_vect)
{
    if (tx_head == tx_tail) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0);
        return;
    }
    UDR0 = tx_buf[tx_tail];
    tx_tail = (uint8_t)((tx_tail + 1u) & (TX_RING - 1u));
}

ISR(TIMER0_COMPA_vect) { millis++; }

/* Quadrature step per (previous << 2 | current) state, bit 0 = A, bit 1 = B, A leading B when
 * the count rises. Two bits changing at once is a missed edge: no step. */
static const int8_t quad[16] = {0, 1, -1, 0, -1, 0, 0, 1, 1, 0, 0, -1, 0, -1, 1, 0};

static inline void decode(uint8_t prev, uint8_t now, uint8_t pairs, const uint8_t *which)
{
    uint8_t changed = prev ^ now;
    for (uint8_t i = 0; i < pairs; i++, prev >>= 2, now >>= 2, changed >>= 2) {
        if (changed & 3u)
            enc[which[i]] += quad[((prev & 3u) << 2) | (now & 3u)];
    }
}

static const uint8_t enc_on_b[4] = {ACT_LEG_C, ACT_LEG_L, ACT_LEG_R, ACT_FEED};
static const uint8_t enc_on_j[3] = {ACT_JOINT_L, ACT_JOINT_R, ACT_ALIGN};

ISR(PCINT0_vect)
{
    uint8_t now = PINB;
    decode(enc_port_b, now, 4, enc_on_b);
    enc_port_b = now;
}

/* The joints' and alignment's encoders (at most 800 counts/s) are polled at 4 kHz rather than
 * on port J's pin-change interrupt, which Debian's simavr 1.6 does not model: the same firmware
 * then runs on the board and in the loop. */
ISR(TIMER2_COMPA_vect)
{
    uint8_t now = PINJ & 0x3Fu;
    if (now != enc_port_j) {
        decode(enc_port_j, now, 3, enc_on_j);
        enc_port_j = now;
    }
}

static void pwm_timers(void)
{
    /* Mode 14: fast PWM, TOP = ICR, no prescaler: 16 MHz / 800 = 20 kHz. */
    TCCR3A = _BV(COM3A1) | _BV(COM3B1) | _BV(COM3C1) | _BV(WGM31);
    TCCR3B = _BV(WGM33) | _BV(WGM32) | _BV(CS30);
    ICR3 = DUTY_MAX;
    TCCR4A = _BV(COM4A1) | _BV(COM4B1) | _BV(COM4C1) | _BV(WGM41);
    TCCR4B = _BV(WGM43) | _BV(WGM42) | _BV(CS40);
    ICR4 = DUTY_MAX;
    TCCR5A = _BV(COM5A1) | _BV(COM5B1) | _BV(WGM51);
    TCCR5B = _BV(WGM53) | _BV(WGM52) | _BV(CS50);
    ICR5 = DUTY_MAX;
    OCR3A = OCR3B = OCR3C = OCR4A = OCR4B = OCR4C = OCR5A = OCR5B = 0;
    DDRE |= _BV(PE3) | _BV(PE4) | _BV(PE5);
    DDRH |= _BV(PH3) | _BV(PH4) | _BV(PH5);
    DDRL |= _BV(PL3) | _BV(PL4);
}

void hal_init(void)
{
    /* Directions PA0..PA7, drivers' enable PC0 (low: every driver asleep), loop pin PG5. */
    DDRA = 0xFF;
    PORTA = 0;
    DDRC = _BV(PC0);
    /* Pull-ups: driver fault PC1 (low = fault), e-stop loop PC2 and the normally-closed limit
     * switches PC4..PC7 (high = pressed or a broken wire). */
    PORTC = _BV(PC1) | _BV(PC2) | _BV(PC4) | _BV(PC5) | _BV(PC6) | _BV(PC7);
    DDRG |= _BV(PG5);
    pwm_timers();
    /* HX711 on port K: clock PK4 out (low), data PK0..PK3 in. (Not port L: PL0/PL1 are the
     * input-capture pins of timers 4 and 5.) */
    DDRK = _BV(PK4);
    PORTK = 0;
    /* Encoders: port B all, port J 0..5, with pull-ups (open-collector Hall sensors). */
    DDRB = 0;
    PORTB = 0xFF;
    DDRJ &= (uint8_t)~0x3Fu;
    PORTJ |= 0x3Fu;
    enc_port_b = PINB;
    enc_port_j = PINJ & 0x3Fu;
    for (uint8_t i = 0; i < ENC_COUNT; i++)
        enc[i] = 0;
    enc[ACT_JOINT_L] = BOOT_JOINT_COUNT;
    enc[ACT_JOINT_R] = BOOT_JOINT_COUNT;
    PCMSK0 = 0xFF;
    PCICR = _BV(PCIE0);
    /* Timer2: CTC at 4 kHz (32 prescaler, 125 counts) polls port J's encoders: five samples a
     * count at their top speed of 800 counts/s. */
    TCCR2A = _BV(WGM21);
    TCCR2B = _BV(CS21) | _BV(CS20);
    OCR2A = 124;
    TIMSK2 = _BV(OCIE2A);
    /* UART0 115200 8N1: U2X, UBRR 16 (117647 baud, +2.1 %, as every Mega does). */
    UCSR0A = _BV(U2X0);
    UBRR0 = 16;
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
    /* Timer0: CTC at 1 kHz (64 prescaler, 250 counts). */
    TCCR0A = _BV(WGM01);
    TCCR0B = _BV(CS01) | _BV(CS00);
    OCR0A = 249;
    TIMSK0 = _BV(OCIE0A);
    /* ADC0: supply through its divider, AVcc reference, 125 kHz ADC clock. */
    ADMUX = _BV(REFS0);
    ADCSRA = _BV(ADEN) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0) | _BV(ADSC);
    wdt_enable(WDTO_120MS);
    sei();
}

uint32_t hal_millis(void)
{
    uint32_t m;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { m = millis; }
    return m;
}

uint8_t hal_uart_pop(uint8_t *byte)
{
    if (rx_head == rx_tail)
        return 0;
    *byte = rx_buf[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1u) & (RX_RING - 1u));
    return 1;
}

size_t hal_uart_room(void)
{
    return (size_t)((tx_tail - tx_head - 1u) & (TX_RING - 1u));
}

void hal_uart_write(const uint8_t *bytes, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        uint8_t next = (uint8_t)((tx_head + 1u) & (TX_RING - 1u));
        while (next == tx_tail)
            wdt_reset();
        tx_buf[tx_head] = bytes[i];
        tx_head = next;
        UCSR0B |= _BV(UDRIE0);
    }
}

/* HX711 data pins on port K: central, left, right leg, bit. */
static const uint8_t hx_pin[HX711_COUNT] = {_BV(PK0), _BV(PK1), _BV(PK2), _BV(PK3)};
#define HX_MASK (_BV(PK0) | _BV(PK1) | _BV(PK2) | _BV(PK3))

static int16_t to_force(int32_t raw)
{
    /* Sign-extend 24 bits, then calibrate (tare 0: set per cell on the bench). */
    if (raw & 0x800000L)
        raw |= (int32_t)0xFF000000L;
    int32_t dn = raw / HX711_COUNTS_PER_DN;
    return (int16_t)(dn > 32767 ? 32767 : (dn < -32768 ? -32768 : dn));
}

void hal_hx711_poll(uint32_t now_ms)
{
    uint8_t pins = PINK & HX_MASK;
    if (pins == HX_MASK)
        return;
    uint8_t ready = (uint8_t)(~pins & HX_MASK);
    /* Wait for all four unless one has been silent too long (then read the others alone). */
    if (ready != HX_MASK) {
        uint8_t overdue = 0;
        for (uint8_t i = 0; i < HX711_COUNT; i++)
            if (!(ready & hx_pin[i]) && (uint32_t)(now_ms - force_ms[i]) > HX711_STALE_MS)
                overdue = 1;
        if (!overdue)
            return;
    }
    int32_t raw[HX711_COUNT] = {0, 0, 0, 0};
    /* 24 data pulses then one more: channel A, gain 128 for the next conversion. Each high
     * phase is a few cycles with interrupts off (the HX711 powers down past 60 us). */
    for (uint8_t bit = 0; bit < 25; bit++) {
        ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
        {
            PORTK |= _BV(PK4);
            __asm__ __volatile__("nop\n\tnop\n\tnop\n\tnop");
            PORTK &= (uint8_t)~_BV(PK4);
        }
        if (bit == 24)
            break;
        uint8_t v = PINK;
        for (uint8_t i = 0; i < HX711_COUNT; i++)
            raw[i] = (raw[i] << 1) | ((v & hx_pin[i]) ? 1 : 0);
    }
    for (uint8_t i = 0; i < HX711_COUNT; i++) {
        if (ready & hx_pin[i]) {
            force[i] = to_force(raw[i]);
            force_ms[i] = now_ms;
        }
    }
}

void hal_read_inputs(struct fw_inputs *in, uint32_t now_ms)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        for (uint8_t i = 0; i < ENC_COUNT; i++)
            in->enc[i] = enc[i];
    }
    in->force_stale = 0;
    for (uint8_t i = 0; i < HX711_COUNT; i++) {
        in->force[i] = force[i];
        if ((uint32_t)(now_ms - force_ms[i]) > HX711_STALE_MS)
            in->force_stale |= (uint8_t)(1u << i);
    }
    uint8_t c = PINC;
    in->switches = (uint8_t)((c >> 4) & 0x0Fu);
    in->estop_pressed = (c & _BV(PC2)) ? 1 : 0;
    in->driver_fault = (c & _BV(PC1)) ? 0 : 1;
    if (!(ADCSRA & _BV(ADSC))) {
        uint32_t adc = ADC;
        /* mV = adc * 5000 * SUPPLY_DIVIDER / 1023, as a multiply and a shift (Q10). */
        supply_mv = (uint16_t)((adc * (5000UL * SUPPLY_DIVIDER * 1024UL / 1023UL)) >> 10);
        ADCSRA |= _BV(ADSC);
    }
    in->supply_mv = supply_mv;
}

static uint16_t duty_now[ACT_COUNT];

static void set_duty(uint8_t a, uint16_t d)
{
    /* Compare registers are written only when the duty changes. */
    if (duty_now[a] == d)
        return;
    duty_now[a] = d;
    switch (a) {
    case ACT_LEG_C: OCR3A = d; break;
    case ACT_LEG_L: OCR3B = d; break;
    case ACT_LEG_R: OCR3C = d; break;
    case ACT_JOINT_L: OCR4A = d; break;
    case ACT_JOINT_R: OCR4B = d; break;
    case ACT_FEED: OCR4C = d; break;
    case ACT_ALIGN: OCR5A = d; break;
    default: OCR5B = d; break;
    }
}

void hal_write_outputs(const struct fw_outputs *out)
{
    uint8_t dir = 0;
    for (uint8_t a = 0; a < ACT_COUNT; a++) {
        int16_t d = out->duty[a];
        if (d > 0)
            dir |= (uint8_t)(1u << a);
        set_duty(a, (uint16_t)(d < 0 ? -d : d));
    }
    PORTA = dir;
    if (out->drivers_on)
        PORTC |= _BV(PC0);
    else
        PORTC &= (uint8_t)~_BV(PC0);
}

void hal_loop_pin(uint8_t high)
{
    if (high)
        PORTG |= _BV(PG5);
    else
        PORTG &= (uint8_t)~_BV(PG5);
}

void hal_idle(uint32_t last_tick)
{
    /* Checked with interrupts off; sei's next instruction (sleep) runs before any interrupt, so
     * a byte or tick arriving in between wakes it at once instead of being slept through. */
    cli();
    if (rx_head == rx_tail && millis == last_tick) {
        set_sleep_mode(SLEEP_MODE_IDLE);
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
    }
    sei();
}

void hal_kick_watchdog(void) { wdt_reset(); }

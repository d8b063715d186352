/* The main loop: bytes from the agent as they come, the load cells when ready, and on each
 * 1 ms tick the control step and whatever frame is due. */
#include "hal.h"

static struct fw fw;
static uint8_t frame[FW_FRAME_MAX];
static struct fw_inputs in;

int main(void)
{
    hal_init();
    hal_uart_write(frame, fw_boot(&fw, frame));
    /* A reset by the hardware watchdog (a hung loop) says so after the boot Hello. */
    size_t why = fw_reset_report(&fw, hal_reset_flags(), frame);
    if (why)
        hal_uart_write(frame, why);
    uint32_t last_tick = hal_millis();
    for (;;) {
        hal_kick_watchdog();
#ifdef STINGER_HANG_HOOK
        /* Test build only: a hung loop, with an agent connected; interrupts run on. */
        if (fw.streaming && hal_hang_requested())
            for (;;) {
            }
#endif
        uint8_t b;
        while (hal_uart_pop(&b)) {
            size_t n = fw_receive(&fw, b, hal_millis(), frame);
            if (n)
                hal_uart_write(frame, n);
        }
        uint32_t now = hal_millis();
        hal_hx711_poll(now);
        if (now == last_tick) {
            hal_idle(last_tick);
            continue;
        }
        last_tick = now;
        hal_loop_pin(1);
        hal_read_inputs(&in, now);
        fw_control(&fw, &in, now);
        hal_write_outputs(&fw.out);
        size_t n = fw_due_frame(&fw, now, frame, hal_uart_room());
        if (n)
            hal_uart_write(frame, n);
        hal_loop_pin(0);
    }
}

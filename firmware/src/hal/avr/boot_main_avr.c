/*
 * boot_main_avr.c - the CAN bootloader in the AT90CAN32 boot section (4 KiB at 0x7000,
 * BOOTSZ = 00, BOOTRST programmed so every reset starts here).
 *
 * Implements the parts of hal.h and boot_hal.h the portable bootloader uses, polls the CAN
 * controller (no interrupts, so the application's vector table is never needed here) and runs
 * the boot flow of thesis 5.2 (bootflow.h).
 */
#include <avr/boot.h>
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/wdt.h>
#include <util/delay.h>

#include "../../boot/boot_hal.h"
#include "../../boot/bootproto.h"
#include "../hal.h"
#include "avr_can.h"
#include "hal_avr.h"

static struct bl boot;

/* --- hal.h, the part the bootloader uses ---------------------------------------------------- */
hal_irq_state_t hal_irq_save(void) { return 0; } /* interrupts stay off in the bootloader */
void hal_irq_restore(hal_irq_state_t state) { (void)state; }
bool hal_can_send(uint16_t id, const uint8_t *data, uint8_t len) { return avr_can_send(id, data, len); }
uint8_t hal_eeprom_read(uint16_t addr) { return eeprom_read_byte((const uint8_t *)(uintptr_t)addr); }
void hal_eeprom_update(uint16_t addr, uint8_t value) { eeprom_update_byte((uint8_t *)(uintptr_t)addr, value); }

void hal_watchdog_reset(void)
{
    for (uint8_t i = 0; i < 200 && avr_can_tx_pending(); i++) {
        _delay_us(100);
    }
    wdt_enable(WDTO_15MS);
    for (;;) {
    }
}

/* --- boot_hal.h ------------------------------------------------------------------------------ */
void bhal_flash_write_page(uint32_t addr, const uint8_t *page)
{
    eeprom_busy_wait(); /* SPM and EEPROM writes must not overlap */
    boot_page_erase_safe(addr);
    for (uint16_t i = 0; i < BOOT_PAGE_BYTES; i += 2) {
        uint16_t word = (uint16_t)(page[i] | ((uint16_t)page[i + 1] << 8));
        boot_page_fill_safe(addr + i, word);
    }
    boot_page_write_safe(addr);
    boot_rww_enable_safe(); /* the application section can be read back again */
}

uint8_t bhal_flash_read(uint32_t addr)
{
    return pgm_read_byte((uint16_t)addr);
}

bool bhal_app_present(void)
{
    return pgm_read_word(0) != 0xFFFFu; /* the reset vector of an application put in by JTAG */
}

/* --- boot flow --------------------------------------------------------------------------------- */
static void run_application(uint8_t cause)
{
    CANGCON = (1 << SWRES); /* the application starts from a reset controller */
    TCCR1B = 0;
    GPIOR0 = cause;
    GPIOR1 = AVR_CAUSE_MARKER;
    ((void (*)(void))0)();
}

int main(void)
{
    uint8_t cause = MCUSR & 0x1Fu;
    MCUSR = 0;
    wdt_disable();

    uint8_t flag = eeprom_read_byte((const uint8_t *)BOOT_EE_FLAG);
    if (boot_decide(cause, flag, bl_app_valid()) == BOOT_RUN_APP) {
        run_application(cause);
    }

    avr_can_init(false);
    /* Timer1 as a 1 ms time base: CTC, prescaler 64, OCR1A 249 */
    OCR1A = (uint16_t)(F_CPU / 64ul / 1000ul - 1ul);
    TCCR1B = (1 << WGM12) | (1 << CS11) | (1 << CS10);
    bl_init(&boot);
    for (;;) {
        uint16_t id;
        uint8_t data[8];
        uint8_t len;
        enum bl_event ev = BL_STAY;
        if (avr_can_receive(&id, data, &len)) {
            ev = bl_on_frame(&boot, id, data, len);
        }
        if (TIFR1 & (1 << OCF1A)) {
            TIFR1 = (1 << OCF1A);
            if (ev == BL_STAY) ev = bl_elapsed_ms(&boot, 1);
        }
        if (ev == BL_RUN_APP) {
            hal_watchdog_reset(); /* the flag now says "from bootloader": the reset runs the app */
        }
    }
}

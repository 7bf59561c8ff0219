/* avr_can.c - AT90CAN32 CAN controller (see avr_can.h). */
#include "avr_can.h"

#include <avr/interrupt.h>
#include <avr/io.h>

static void select_mob(uint8_t mob)
{
    CANPAGE = (uint8_t)(mob << 4); /* auto-increment on, data index 0 */
}

static void arm_rx(void)
{
    CANSTMOB = 0;
    CANIDT1 = CANIDT2 = CANIDT3 = CANIDT4 = 0;
    CANIDM1 = CANIDM2 = CANIDM3 = 0;
    CANIDM4 = 0;                          /* no id, RTR or IDE bit compared: accept all */
    CANCDMOB = (uint8_t)((1 << CONMOB1) | 8u); /* enable reception, standard ids */
}

void avr_can_init(bool rx_interrupts)
{
    CANGCON = (1 << SWRES);
    CANBT1 = AVR_CANBT1;
    CANBT2 = AVR_CANBT2;
    CANBT3 = AVR_CANBT3;
    for (uint8_t mob = 0; mob < 15; mob++) {
        select_mob(mob);
        CANSTMOB = 0;
        CANCDMOB = 0;
    }
    for (uint8_t mob = AVR_CAN_RX_FIRST; mob < AVR_CAN_RX_FIRST + AVR_CAN_RX_MOBS; mob++) {
        select_mob(mob);
        arm_rx();
    }
    if (rx_interrupts) {
        CANIE2 = (uint8_t)(((1u << AVR_CAN_RX_MOBS) - 1u) << AVR_CAN_RX_FIRST);
        CANIE1 = 0;
        CANGIE = (1 << ENIT) | (1 << ENRX);
    } else {
        CANGIE = 0;
    }
    CANGCON = (1 << ENASTB);
    while (!(CANGSTA & (1 << ENFG))) {
    }
}

bool avr_can_send(uint16_t id, const uint8_t *data, uint8_t len)
{
    bool sent = false;
    uint8_t sreg = SREG;
    cli(); /* the receive interrupt also moves CANPAGE */
    uint8_t page = CANPAGE;
    for (uint8_t mob = 0; mob < AVR_CAN_TX_MOBS && !sent; mob++) {
        if (CANEN2 & (1u << mob)) continue; /* still transmitting */
        select_mob(mob);
        CANSTMOB = 0;
        CANIDT1 = (uint8_t)(id >> 3);
        CANIDT2 = (uint8_t)(id << 5);
        CANIDT3 = 0;
        CANIDT4 = 0; /* data frame (RTRTAG 0) */
        for (uint8_t i = 0; i < len; i++) CANMSG = data[i];
        CANCDMOB = (uint8_t)((1 << CONMOB0) | (len & 0x0Fu)); /* enable transmission */
        sent = true;
    }
    CANPAGE = page;
    SREG = sreg;
    return sent;
}

bool avr_can_receive(uint16_t *id, uint8_t *data, uint8_t *len)
{
    bool got = false;
    uint8_t sreg = SREG;
    cli();
    uint8_t page = CANPAGE;
    for (uint8_t mob = AVR_CAN_RX_FIRST; mob < AVR_CAN_RX_FIRST + AVR_CAN_RX_MOBS && !got; mob++) {
        select_mob(mob);
        uint8_t st = CANSTMOB;
        if (st & (1 << RXOK)) {
            *id = (uint16_t)(((uint16_t)CANIDT1 << 3) | (CANIDT2 >> 5));
            uint8_t n = CANCDMOB & 0x0Fu;
            *len = n > 8 ? 8 : n;
            for (uint8_t i = 0; i < *len; i++) data[i] = CANMSG;
            got = true;
        }
        if (st != 0) arm_rx(); /* also clears error flags of a bad reception */
    }
    CANPAGE = page;
    SREG = sreg;
    return got;
}

bool avr_can_tx_pending(void)
{
    return (CANEN2 & ((1u << AVR_CAN_TX_MOBS) - 1u)) != 0;
}
